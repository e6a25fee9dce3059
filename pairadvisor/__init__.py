"""pairadvisor's wiring: the command line and (later) the advisory loop and the recorder.

Nothing in ``advisor``, ``link`` or ``sim`` imports from here.
"""

__version__ = "0.1.0"
