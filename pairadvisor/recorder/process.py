"""The live loop's recorder in a process of its own: the loop hands each cycle's data over and
never waits for rerun.

A ``Recorder`` cycle costs the loop 1.3-2.3 ms of rerun's logging (issue 14: p99 within 5 % of
the 100 ms cycle, recording included); handed to ``RecorderProcess`` it costs a queue append,
the pickling (~20 µs for an advisory) done by the queue's feeder thread. The child process
builds the same ``Recorder`` from the same arguments and logs the same data in the same
order: the file is the one the loop's own recorder would have written. Logging stays a
separate layer fed with data, and now one that cannot stall the advisory: a slow disk or
viewer fills the queue (``QUEUE_MAX`` cycles), whose overflow is dropped and counted
(``dropped``), never waited for.

A failure in the child — the recorder could not be made, the disk is full, rerun's writer
failed, the process died — reaches the loop as ``RecordingError`` at its next call (the loop
drops the recording, says so once and advises on), or from ``close``.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import queue
import signal
from pathlib import Path
from typing import Any

from .failure import RecordingError

#: Cycles the queue holds before new ones are dropped (a minute at 10 Hz).
QUEUE_MAX = 600
#: ``close`` waits this long for the child to flush and end its recording, s.
CLOSE_WAIT_S = 40.0
#: ``abandon`` waits this long for the child to end before it is killed, s.
ABANDON_WAIT_S = 3.0
#: The child checks this often that the loop's process still lives, s.
PARENT_CHECK_S = 1.0


def _serve(path: str | None, options: dict, inbox, outbox) -> None:
    """The child: a ``Recorder`` writing ``path`` made with ``options``, fed from ``inbox``
    (``(method, args)`` until ``close`` or ``abandon``); errors and the end go to ``outbox``."""
    from . import Recorder

    # Ctrl-C in a terminal reaches the whole process group, SIGTERM may too: the loop stops
    # cleanly and then closes this recording, which must not die first
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    parent = os.getppid()
    try:
        rec = Recorder(path, **options)
    except (OSError, RuntimeError, ValueError) as e:
        outbox.put(("error", f"cannot record to {path}: {e}"))
        return
    while True:
        try:
            method, args = inbox.get(timeout=PARENT_CHECK_S)
        except queue.Empty:
            if os.getppid() != parent:  # the loop's process is gone (killed): end the file
                rec.abandon()
                return
            continue
        try:
            if method == "abandon":
                rec.abandon()
                outbox.put(("ended", None))
                return
            getattr(rec, method)(*args)
            if method == "close":
                outbox.put(("ended", None))
                return
        except RecordingError as e:
            outbox.put(("error", str(e)))
            if method != "close":
                rec.abandon()
            return


class RecorderProcess:
    """A ``Recorder`` (same arguments: ``path`` and the keyword ``options``) run in a child
    process (module docstring). ``cycle`` and ``fleet`` as ``Recorder``'s, never waiting;
    ``close`` and ``abandon`` end it. ``dropped``: cycles the full queue could not take."""

    def __init__(self, path: str | Path | None = None, **options: Any):
        self.path = None if path is None else Path(path)
        ctx = mp.get_context("spawn")  # rerun's threads and sockets are not forked
        self._inbox = ctx.Queue(QUEUE_MAX)
        self._outbox = ctx.Queue()
        self._proc = ctx.Process(
            target=_serve,
            args=(None if path is None else str(path), options, self._inbox, self._outbox),
            name="pairadvisor-recorder",
            daemon=True,
        )
        self._proc.start()
        self.failed = False
        self.dropped = 0
        self._ended = False

    def _check(self) -> None:
        """Raise ``RecordingError`` for a failure the child reported, or its death."""
        try:
            kind, text = self._outbox.get_nowait()
        except queue.Empty:
            if self._proc.is_alive():
                return
            kind, text = "error", f"the recorder process ended (exit {self._proc.exitcode})"
        self.failed = True
        if kind == "ended":
            text = "the recorder process ended early"
        raise RecordingError(text)

    def _send(self, method: str, args: tuple) -> None:
        self._check()
        try:
            self._inbox.put_nowait((method, args))
        except queue.Full:
            self.dropped += 1

    def cycle(self, *args: Any) -> None:
        """``Recorder.cycle`` with the same positional ``args``, in the child."""
        self._send("cycle", args)

    def fleet(self, fleet: Any) -> None:
        """``Recorder.fleet`` of the ``fleet`` advisory, in the child."""
        self._send("fleet", (fleet,))

    def close(self) -> None:
        """The child flushes and ends its recording (``Recorder.close``), waited for up to
        ``CLOSE_WAIT_S``. Raises ``RecordingError`` when it could not be written to the end."""
        if self._ended:
            return
        self._ended = True
        try:
            self._check()
            self._inbox.put(("close", ()), timeout=CLOSE_WAIT_S)
            kind, text = self._outbox.get(timeout=CLOSE_WAIT_S)
        except queue.Empty:
            kind, text = "error", f"the recorder did not finish within {CLOSE_WAIT_S:.0f} s"
        except queue.Full:
            kind, text = "error", "the recorder is not reading its queue"
        except RecordingError as e:
            kind, text = "error", str(e)
        finally:
            self._join()
        if kind == "error":
            self.failed = True
            raise RecordingError(text)

    def abandon(self) -> None:
        """End the child's recording without waiting for it (``ABANDON_WAIT_S``, then it is
        killed)."""
        if self._ended:
            return
        self._ended = True
        with contextlib.suppress(queue.Full):
            self._inbox.put_nowait(("abandon", ()))
        self._join(ABANDON_WAIT_S)

    def _join(self, wait_s: float = ABANDON_WAIT_S) -> None:
        self._proc.join(wait_s)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join(1.0)
        for q in (self._inbox, self._outbox):
            q.cancel_join_thread()
            q.close()

    @property
    def pid(self) -> int | None:
        """The child's process id (its memory is the recording's, e.g. for a soak)."""
        return self._proc.pid
