"""The progress bar of ``eval`` on stderr: done / total, rate and ETA."""

from __future__ import annotations

import time
from typing import TextIO


class Progress:
    """A one-line bar on ``out`` for ``total`` encounters, redrawn at most every
    ``every_s`` seconds (and at the end); on a file, not a terminal (a log of a long run), a
    line every 30 s at most.

    :param out: where it is drawn (stderr), or None for none.
    :param total: how many encounters.
    :param every_s: the least time between redraws, s.
    """

    def __init__(self, out: TextIO | None, total: int, every_s: float = 0.2):
        self.out, self.total, self.every_s = out, total, every_s
        self.tty = out is not None and getattr(out, "isatty", lambda: False)()
        if out is not None and not self.tty:
            self.every_s = max(every_s, 30.0)
        self.done = 0
        self.t0 = time.monotonic()
        self._drawn = -1.0

    def add(self, k: int = 1) -> None:
        """``k`` more encounters done.

        :param k: how many.
        """
        self.done += k
        now = time.monotonic()
        if self.out is None or (now - self._drawn < self.every_s and self.done < self.total):
            return
        self._drawn = now
        el = now - self.t0
        rate = self.done / el * 60.0 if el > 0 else 0.0
        eta = el / self.done * (self.total - self.done) if self.done else 0.0
        w = 30
        bar = "#" * (w * self.done // self.total) + "." * (w - w * self.done // self.total)
        start, end = ("\r", "") if self.tty else ("", "\n")
        self.out.write(
            f"{start}eval [{bar}] {self.done}/{self.total}  {rate:7.1f} enc/min  "
            f"eta {_hms(eta)}{end}"
        )
        self.out.flush()

    def close(self) -> None:
        """End the bar's line."""
        if self.out is not None and self.tty:
            self.out.write("\n")
            self.out.flush()


def _hms(s: float) -> str:
    s = round(s)
    return f"{s // 3600:d}:{s // 60 % 60:02d}:{s % 60:02d}"
