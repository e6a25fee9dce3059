"""``python -m sim``: the simulated pair alone (the same as ``pairadvisor sim``)."""

import argparse
import sys

from .options import add_arguments
from .server import SimError, main

parser = argparse.ArgumentParser(prog="python -m sim", description=__doc__)
add_arguments(parser)
try:
    sys.exit(main(parser.parse_args()))
except SimError as e:
    sys.stderr.write(f"sim: error: {e}\n")
    sys.exit(2)
except KeyboardInterrupt:
    sys.exit(130)
