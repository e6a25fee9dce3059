"""The advisory loop's bookkeeping of each cycle: into the recording, and its cost.

A mixin of ``pairadvisor.loop.AdvisoryLoop`` (which provides ``link``, ``config``,
``summary``, ``recorder`` and ``on_recording_error``). The recorder is fed data; a recording
that cannot be written is dropped and said once, and advising goes on.
"""

from __future__ import annotations

import sys
import time

from advisor.physical.advisory import Advisory
from advisor.physical.fleet import FleetAdvisory

from .recorder import LinkStats, RecordingError


class Recording:
    """The cycle into the recording, and the cycle's cost (module docstring)."""

    def _record(self, now: float, adv: Advisory, fleet: FleetAdvisory, states) -> None:
        """The cycle into the recording. A recording that cannot be written (``RecordingError``:
        the disk full) is dropped, said once (an event, a line on stderr) and the advisory goes
        on: advising never depends on logging."""
        stats = LinkStats(
            {k: v.rate_hz(now) for k, v in self.link.vehicles.items()},
            self.link.counts["malformed"],
            self.link.counts["foreign"],
        )
        al = self.config.alerting
        present = [states[k] for k in (adv.pair or fleet.order[0])]
        try:
            self.recorder.cycle(
                now, self.summary.cycles, adv, present, al.required_miss_m, al.latency_s, stats
            )
            if len(fleet.order) > 1:
                self.recorder.fleet(fleet)
        except RecordingError as e:
            self._drop_recording(e)

    def _drop_recording(self, e: RecordingError) -> None:
        """The recording failed (``e``): dropped, said once (an event, a line on stderr)."""
        self.recorder = None
        self.recording_error = f"recording dropped: {e}"
        self.link.events.append(self.recording_error)
        sys.stderr.write(f"logs: {e}: running without a recording\n")
        sys.stderr.flush()
        if self.on_recording_error is not None:
            self.on_recording_error(self.recording_error)

    def _record_cycle(self, t0: float, state: str) -> None:
        """A cycle's cost: decoding the telemetry received since the last cycle, plus the
        cycle itself (advisory, commands, recording) from ``t0`` (``time.perf_counter``), kept
        with the alerting ``state`` it ended in ("waiting" before two vehicles are known)."""
        decode = self.link.busy_s
        self.link.busy_s = 0.0
        self.summary.cycles += 1
        self.summary.cycle_ms.append((time.perf_counter() - t0 + decode) * 1e3)
        self.summary.cycle_states.append(state)
