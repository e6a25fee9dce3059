"""The live loop's recorder in a process of its own: the loop hands each cycle's data over and
never waits for rerun.

A ``Recorder`` cycle costs the loop 1.3-2.3 ms of rerun's logging (issue 14: p99 within 5 % of
the 100 ms cycle, recording included); handed to ``RecorderProcess`` it costs a queue append,
the pickling (~20 µs for an advisory) being done by a feeder thread. The child
(``python -m pairadvisor.recorder.process``, whatever the parent's main module is) builds the
same ``Recorder`` from the same arguments and logs the same data in the same order: the file is
the one the loop's own recorder would have written (tests/test_recording_process.py). Logging
stays a separate layer fed with data, and now one that cannot stall the advisory: a slow disk
or viewer fills the queue (``QUEUE_MAX`` cycles), whose overflow is dropped and counted
(``dropped``), never waited for. The child runs ``NICE`` below the loop and ignores SIGINT and
SIGTERM (Ctrl-C reaches a terminal's whole process group: the loop stops, then closes the
recording); it ends its file when its input ends (the loop's process is gone).

A failure in the child — the recorder could not be made, the disk is full, rerun's writer
failed, the process died — reaches the loop as ``RecordingError`` at its next call (the loop
drops the recording, says so once and advises on), or from ``close``.

Frames on the pipes: a 4-byte little-endian length, then a pickle: ``(method, args)`` to the
child (``init`` first), ``(kind, text)`` back (``error``, ``ended``).
"""

from __future__ import annotations

import contextlib
import os
import pickle
import queue
import signal
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, BinaryIO

from .failure import RecordingError

#: Cycles the queue holds before new ones are dropped (a minute at 10 Hz).
QUEUE_MAX = 600
#: ...and before a lockstep run waits for the child (10 simulated minutes: a demo never waits,
#: the child catches up while it starts and later; ~15 kB a cycle held meanwhile).
QUEUE_LOSSLESS = 6000
#: ``close`` waits this long for the child to flush and end its recording, s.
CLOSE_WAIT_S = 40.0
#: ``sync`` waits this long for the child to catch up, s.
SYNC_WAIT_S = 10.0
#: ``abandon`` waits this long for the child to end before it is killed, s.
ABANDON_WAIT_S = 3.0
#: The child's scheduling priority below the loop's (``os.nice``): on a busy machine the
#: recording waits, not the advisory.
NICE = 10
_HEADER = struct.Struct("<I")


def _write(out: BinaryIO, obj: Any) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    out.write(_HEADER.pack(len(data)) + data)
    out.flush()


def _read(inp: BinaryIO) -> Any:
    """The next frame's object; EOFError at the end of the stream."""
    head = inp.read(_HEADER.size)
    if len(head) < _HEADER.size:
        raise EOFError
    size = _HEADER.unpack(head)[0]
    data = inp.read(size)
    if len(data) < size:
        raise EOFError
    return pickle.loads(data)  # our own parent's frames, on our own pipe


class RecorderProcess:
    """A ``Recorder`` (same arguments: ``path`` and the keyword ``options``) run in a child
    process (module docstring). ``cycle`` and ``fleet`` as ``Recorder``'s, never waiting —
    unless ``lossless`` (a lockstep run, whose clock is the simulator's: a full queue is waited
    for, up to ``CLOSE_WAIT_S``); ``close`` and ``abandon`` end it. ``dropped``: cycles the
    full queue could not take."""

    def __init__(self, path: str | Path | None = None, *, lossless: bool = False, **options: Any):
        self.path = None if path is None else Path(path)
        self.lossless = lossless  # a lockstep run waits for the recorder (simulated time)
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "pairadvisor.recorder.process"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
        )
        self._inbox: queue.Queue = queue.Queue(QUEUE_LOSSLESS if lossless else QUEUE_MAX)
        self._outbox: queue.Queue = queue.Queue()
        self._inbox.put(("init", (None if path is None else str(path), options)))
        threading.Thread(target=self._feed, name="recorder-feed", daemon=True).start()
        threading.Thread(target=self._hear, name="recorder-hear", daemon=True).start()
        self.failed = False
        self.dropped = 0
        self._ended = False

    @property
    def pid(self) -> int:
        """The child's process id (its memory is the recording's, e.g. for a soak)."""
        return self._proc.pid

    def _feed(self) -> None:
        """The feeder thread: the queue's frames to the child, until ``close``/``abandon``."""
        try:
            while True:
                msg = self._inbox.get()
                _write(self._proc.stdin, msg)
                if msg[0] in ("close", "abandon"):
                    break
        except (OSError, ValueError):  # the child is gone: ``_check`` says so
            pass
        with contextlib.suppress(OSError):
            self._proc.stdin.close()

    def _hear(self) -> None:
        """The reader thread: the child's reports into the outbox, until its end."""
        with contextlib.suppress(EOFError, OSError, pickle.UnpicklingError):
            while True:
                self._outbox.put(_read(self._proc.stdout))
        self._outbox.put(("gone", None))

    def _next(self, timeout: float | None) -> tuple[str, Any]:
        """The child's next report but a late ``synced`` (a ``sync`` that stopped waiting);
        ``queue.Empty`` when none comes within ``timeout`` s (None: at once)."""
        while True:
            if timeout is None:
                kind, text = self._outbox.get_nowait()
            else:
                kind, text = self._outbox.get(timeout=timeout)
            if kind != "synced":
                return kind, text

    def _check(self) -> None:
        """Raise ``RecordingError`` for a failure the child reported, or its death."""
        try:
            kind, text = self._next(None)
        except queue.Empty:
            return
        self.failed = True
        if kind != "error":
            self._proc.poll()
            text = f"the recorder process ended (exit {self._proc.returncode})"
        raise RecordingError(text)

    def _send(self, method: str, args: tuple) -> None:
        self._check()
        deadline = time.monotonic() + (CLOSE_WAIT_S if self.lossless else 0.0)
        while True:
            try:
                self._inbox.put((method, args), block=self.lossless, timeout=0.1)
                return
            except queue.Full:
                self._check()  # a child that died is said, not waited for
                if time.monotonic() >= deadline:
                    self.dropped += 1
                    return

    def cycle(self, *args: Any) -> None:
        """``Recorder.cycle`` with the same positional ``args``, in the child."""
        self._send("cycle", args)

    def fleet(self, fleet: Any) -> None:
        """``Recorder.fleet`` of the ``fleet`` advisory, in the child."""
        self._send("fleet", (fleet,))

    def sync(self) -> None:
        """The child has logged every cycle handed over and flushed its file
        (``Recorder.sync``), waited for up to ``SYNC_WAIT_S``: a slow child is not a failure.
        Raises ``RecordingError`` when it could not write them."""
        if self._ended:
            return
        self._check()
        try:
            self._inbox.put(("sync", ()), timeout=SYNC_WAIT_S)
            kind, text = self._outbox.get(timeout=SYNC_WAIT_S)
        except (queue.Empty, queue.Full):
            return  # slow, not failed: its answer, when it comes, is passed over (``_next``)
        if kind != "synced":
            self.failed = True
            raise RecordingError(text if kind == "error" else "the recorder process ended")

    def close(self) -> None:
        """The child flushes and ends its recording (``Recorder.close``), waited for up to
        ``CLOSE_WAIT_S``. Raises ``RecordingError`` when it could not be written to the end."""
        if self._ended:
            return
        self._ended = True
        try:
            self._check()
            self._inbox.put(("close", ()), timeout=CLOSE_WAIT_S)
            kind, text = self._next(CLOSE_WAIT_S)
        except queue.Empty:
            kind, text = "error", f"the recorder did not finish within {CLOSE_WAIT_S:.0f} s"
        except queue.Full:
            kind, text = "error", "the recorder is not reading its queue"
        except RecordingError as e:
            kind, text = "error", str(e)
        finally:
            self._join(CLOSE_WAIT_S)
        if kind != "ended":
            self.failed = True
            if kind != "error":
                text = f"the recorder process ended (exit {self._proc.returncode})"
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

    def _join(self, wait_s: float) -> None:
        try:
            self._proc.wait(wait_s)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait(5.0)
        with contextlib.suppress(OSError):
            self._proc.stdout.close()


def _serve(inp: BinaryIO, out: BinaryIO) -> int:
    """The child: a ``Recorder`` made from the first frame on ``inp``, fed the frames after it
    until ``close``, ``abandon`` or the end of ``inp``; errors and the end reported on
    ``out``. Returns the exit status."""
    from . import Recorder

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the loop stops, then closes the recording
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    with contextlib.suppress(OSError):
        os.nice(NICE)
    _, (path, options) = _read(inp)
    try:
        rec = Recorder(path, **options)
    except (OSError, RuntimeError, ValueError) as e:
        _write(out, ("error", f"cannot record to {path}: {e}"))
        return 1
    while True:
        try:
            method, args = _read(inp)
        except EOFError:  # the loop's process is gone: end the file as it is
            rec.abandon()
            return 0
        try:
            if method == "abandon":
                rec.abandon()
                _write(out, ("ended", None))
                return 0
            getattr(rec, method)(*args)
            if method == "sync":
                _write(out, ("synced", None))
            if method == "close":
                _write(out, ("ended", None))
                return 0
        except RecordingError as e:
            _write(out, ("error", str(e)))
            if method != "close":
                rec.abandon()
            return 1


def main() -> int:
    """The child's entry: the frames come on stdin, the reports go on a copy of stdout, and
    stdout itself is pointed at stderr (what rerun or Python print cannot break a frame)."""
    reports = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    return _serve(sys.stdin.buffer, reports)


if __name__ == "__main__":
    sys.exit(main())
