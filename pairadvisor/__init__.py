"""pairadvisor's wiring: the command line (``cli``), the advisory loop (``loop``), the rerun
recorder (``recorder``), the runs behind ``demo``/``run``/``eval`` (``runs``) and their typed
results (``results``), and the offline ``replay`` of a telemetry log.

Nothing in ``advisor``, ``link`` or ``sim`` imports from here.
"""

__version__ = "0.1.0"
