"""Shared test settings. Golden values in these tests come from outside the code under test:
the paper's closed forms and Figure 4, scipy's ODE integrator, mpmath, brute force, symmetry."""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "default",
    deadline=None,  # the first call of a numba kernel loads or compiles it
    max_examples=int(os.environ.get("PAIRADVISOR_HYPOTHESIS_EXAMPLES", "150")),
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("default")
