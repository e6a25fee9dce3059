"""The paper's plane off the cycle's critical path (issue 14): the synthesis diagram (9 ms at
ν = 1, 20-30 ms at ν ≠ 1) is computed in a background thread and logged when ready, at the
times of the cycle that asked for it. The cycle only hands over a request and never waits; a
request not started yet is replaced by a newer one (the latest θ, ω, ν win).
"""

from __future__ import annotations

import threading

import rerun as rr

from .plane import DIAGRAM_GRID, DIAGRAM_GRID_UNEQUAL, log_diagram


class DiagramWorker:
    """One daemon thread drawing diagrams on ``rec``.

    :param rec: the recording stream the diagrams are logged on.
    """

    def __init__(self, rec: rr.RecordingStream):
        self.rec = rec
        self.busy = threading.Lock()  # held while a diagram is computed and logged
        self._cv = threading.Condition()
        self._request: tuple | None = None
        self._stopping = False
        self.drawn = 0  # diagrams logged
        self.replaced = 0  # requests superseded before they started
        self._thread = threading.Thread(target=self._run, name="recorder-diagram", daemon=True)
        self._thread.start()

    def request(self, times: dict, theta: float, omega: float, nu: float, around) -> None:
        """Ask for the diagram of ``theta`` (θ0, rad), ``omega`` (ω), ``nu`` (ν) holding the
        pair at ``around`` (x, y in R1), logged at ``times`` ({timeline: (kind, value)}).
        Returns at once."""
        with self._cv:
            if self._request is not None:
                self.replaced += 1
            self._request = (times, theta, omega, nu, around)
            self._cv.notify()

    def _run(self) -> None:
        """The thread: take the latest request, compute and log it, until stopped."""
        while True:
            with self._cv:
                while self._request is None and not self._stopping:
                    self._cv.wait()
                if self._request is None:
                    return
                req, self._request = self._request, None
            with self.busy:
                self._draw(*req)

    def _draw(self, times: dict, theta: float, omega: float, nu: float, around) -> None:
        """Compute and log one diagram (``theta``, ``omega``, ``nu``, ``around``) at
        ``times``; this thread's own time context is set first (rerun's is per thread)."""
        for name, (kind, value) in times.items():
            self.rec.set_time(name, **{kind: value})
        try:
            log_diagram(
                self.rec, theta, omega, speed_ratio=nu, around=around,
                n=DIAGRAM_GRID if nu == 1.0 else DIAGRAM_GRID_UNEQUAL,
            )  # fmt: skip
            self.drawn += 1
        except Exception as e:  # a view that fails is said, never raised
            self.rec.log("events", rr.TextLog(f"no synthesis diagram here: {e}", level="WARN"))

    def close(self, timeout_s: float = 30.0) -> None:
        """Draw what is pending, then end the thread (waiting at most ``timeout_s``)."""
        with self._cv:
            self._stopping = True
            self._cv.notify()
        self._thread.join(timeout_s)
