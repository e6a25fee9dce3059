"""Finding and starting ArduPilot SITL vehicles (the user's own build; nothing of ArduPilot is in
this project).

The SITL tree is an ArduPilot checkout with ArduPlane and ArduCopter built for SITL as
ArduPilot documents it (``DOCS``), named by ``--sitl-dir`` or the
environment variable ``PAIRADVISOR_SITL_DIR``. From it: the binaries
``build/sitl/bin/arduplane`` and ``arducopter``, and the default parameter files
``sim_vehicle.py`` loads for the "plane" and "quad" models
(``Tools/autotest/models/plane.parm``, ``Tools/autotest/default_params/copter.parm``).

Each vehicle runs as ``BINARY -S --model M --speedup 1 -I N --sysid ID --home LAT,LON,ALT,HDG
--defaults FILE -w`` in a directory of its own (its EEPROM, logs and terminal output there).
Instance N serves MAVLink on TCP 5760 + 10·N (SERIAL0, the setup link here) and 5762 + 10·N
(SERIAL1, the advisor's). Real time only (``--speedup 1``): the advisor times telemetry by
its arrival, as on a real vehicle.
"""

from __future__ import annotations

import os
import signal
import subprocess
from dataclasses import dataclass
from pathlib import Path

ENV = "PAIRADVISOR_SITL_DIR"
DOCS = "https://ardupilot.org/dev/docs/sitl-simulator-software-in-the-loop.html"
_BINARY = {"plane": "arduplane", "copter": "arducopter"}
_MODEL = {"plane": "plane", "copter": "quad"}
_DEFAULTS = {
    "plane": "Tools/autotest/models/plane.parm",
    "copter": "Tools/autotest/default_params/copter.parm",
}


class SitlNotFoundError(RuntimeError):
    """No usable SITL build (the reason and what to do, in words)."""


@dataclass(frozen=True)
class SitlTree:
    """An ArduPilot tree with SITL binaries: ``root`` and the ``binaries`` found, by kind."""

    root: Path
    binaries: dict[str, Path]

    def defaults(self, kind: str) -> Path:
        """ArduPilot's SITL default parameter file for ``kind`` ("plane" or "copter")."""
        return self.root / _DEFAULTS[kind]


def find_tree(sitl_dir: str | None = None, kinds: tuple[str, ...] = ("plane",)) -> SitlTree:
    """The SITL tree named by ``sitl_dir`` or ``$PAIRADVISOR_SITL_DIR``, with the binaries and
    default parameter files of ``kinds``.

    :param sitl_dir: the ArduPilot checkout, or None for the environment variable.
    :param kinds: the vehicle kinds needed.
    :raises SitlNotFoundError: unset, missing, or a binary or defaults file absent.
    """
    where = sitl_dir or os.environ.get(ENV)
    if not where:
        raise SitlNotFoundError(
            f"no ArduPilot SITL: set {ENV} (or --sitl-dir) to an ArduPilot checkout with "
            f"ArduPlane and ArduCopter built for SITL, as ArduPilot documents it ({DOCS})"
        )
    root = Path(where).expanduser().resolve()
    found = {}
    for kind in kinds:
        exe = root / "build" / "sitl" / "bin" / _BINARY[kind]
        if not os.access(exe, os.X_OK):
            raise SitlNotFoundError(f"{exe} is missing: build it for SITL in {root} ({DOCS})")
        if not (root / _DEFAULTS[kind]).is_file():
            raise SitlNotFoundError(f"{root / _DEFAULTS[kind]} is missing (not an ArduPilot tree?)")
        found[kind] = exe
    return SitlTree(root, found)


def ports(instance: int) -> tuple[int, int]:
    """(setup, advisor) TCP ports of SITL instance ``instance``: SERIAL0 and SERIAL1."""
    return 5760 + 10 * instance, 5762 + 10 * instance


class SitlProcess:
    """One running SITL vehicle.

    :param tree: the SITL tree.
    :param kind: "plane" or "copter".
    :param instance: the instance number (ports, see ``ports``).
    :param sysid: its MAVLink system id.
    :param home: "lat,lon,alt,heading".
    :param workdir: its own directory (created).
    """

    def __init__(
        self, tree: SitlTree, kind: str, instance: int, sysid: int, home: str, workdir: Path
    ):
        workdir.mkdir(parents=True, exist_ok=True)
        self.kind, self.instance, self.sysid, self.workdir = kind, instance, sysid, workdir
        self.argv = [
            str(tree.binaries[kind]), "-S", "--model", _MODEL[kind], "--speedup", "1",
            "-I", str(instance), "--sysid", str(sysid), "--home", home,
            "--defaults", str(tree.defaults(kind)), "-w",
        ]  # fmt: skip
        self._out = (workdir / "sitl.log").open("wb")
        self.proc = subprocess.Popen(
            self.argv,
            cwd=workdir,
            stdin=subprocess.DEVNULL,
            stdout=self._out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )

    def alive(self) -> bool:
        """True while the process runs."""
        return self.proc.poll() is None

    def stop(self) -> None:
        """Terminate it (SIGTERM, then SIGKILL after 5 s) and close its output."""
        if self.alive():
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self._out.close()
