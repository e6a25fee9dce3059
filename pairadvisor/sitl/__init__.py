"""Real ArduPilot SITL vehicles in the loop: ``pairadvisor demo --sitl`` (``demo``)."""
