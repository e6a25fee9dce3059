"""Shared test settings. Golden values in these tests come from outside the code under test:
the paper's closed forms and Figure 4, scipy's ODE integrator, mpmath, brute force, symmetry."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "default",
    deadline=None,  # the first call of a numba kernel loads or compiles it
    max_examples=int(os.environ.get("PAIRADVISOR_HYPOTHESIS_EXAMPLES", "150")),
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("default")


# Recordings of the tests go to a temporary folder, never to the repository's logs/: set for
# the whole session before any test module imports pairadvisor (``runs.LOGS`` reads it), and
# inherited by every ``pairadvisor`` subprocess. A test that wants the bare default removes it.
ROOT = Path(__file__).resolve().parents[1]
REPO_LOGS = ROOT / "logs"
_BEFORE = pytest.StashKey[set]()


def _repo_logs() -> set[Path]:
    return set(REPO_LOGS.rglob("*")) if REPO_LOGS.is_dir() else set()


@pytest.hookimpl(trylast=True)  # after pytest's own tmp_path_factory exists
def pytest_configure(config: pytest.Config) -> None:
    """Point ``PAIRADVISOR_LOGS`` at a folder under pytest's base temp (of the ``config``) and
    note what the repository's logs/ holds now."""
    factory = getattr(config, "_tmp_path_factory", None)
    if factory is not None:
        logs = factory.mktemp("pairadvisor-logs", numbered=False)
    else:  # pragma: no cover (pytest without its tmp_path plugin)
        logs = Path(tempfile.mkdtemp(prefix="pairadvisor-logs-"))
    os.environ["PAIRADVISOR_LOGS"] = str(logs)
    config.stash[_BEFORE] = _repo_logs()


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Fail the ``session`` (whatever its ``exitstatus`` was) when a test wrote into the
    repository's logs/."""
    before = session.config.stash.get(_BEFORE, None)
    if before is None:
        return
    new = sorted(p.relative_to(ROOT) for p in _repo_logs() - before)
    if new:
        names = ", ".join(map(str, new[:5])) + (" …" if len(new) > 5 else "")
        print(f"\nERROR: the tests wrote {len(new)} file(s) into the repository's logs/: {names}")
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
