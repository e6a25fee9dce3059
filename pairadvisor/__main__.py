"""``python -m pairadvisor`` is the ``pairadvisor`` command."""

import sys

from .cli import main

sys.exit(main())
