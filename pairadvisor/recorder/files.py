"""A run's two files, the rerun recording (.rrd) and the raw MAVLink tlog, made so that logging
can fail without blinding the advisor and a failed run leaves nothing that looks valid.

Both are written under a temporary name (``NAME.part``) and renamed when the run completes;
a run that fails, or a file that could not be written to the end, is deleted. A directory that
cannot be written (read-only, a path under a regular file, no space) at the start is one
warning line on stderr ("logs: cannot write DIR (…): running without a recording") and the run
goes on without either file. A recording that fails later (the disk fills) is dropped by the
loop (``RecordingError``, raised by ``Recorder.cycle`` at its periodic flush).
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO, TextIO

from . import Recorder, RecordingError
from .process import RecorderProcess


def part_path(path: Path) -> Path:
    """Where ``path`` is written until it is complete: ``path`` with ``.part`` appended."""
    return path.with_name(path.name + ".part")


def warning_line(where: Path, error: BaseException | str) -> str:
    """The one warning line of a log directory ``where`` that cannot be written, ``error`` the
    reason (an exception or its text)."""
    why = error.strerror if isinstance(error, OSError) and error.strerror else str(error)
    return f"logs: cannot write {where} ({why}): running without a recording\n"


@dataclass(frozen=True)
class Viewer:
    """rerun's usual choices: ``save`` a file elsewhere than ``logs/``, ``spawn`` a viewer,
    ``connect`` to a running one (a URL, or "" for the default). A file is always written."""

    save: str | None = None
    spawn: bool = False
    connect: str | None = None

    def recorder(self, path: Path, name: str, *, lockstep: bool = False) -> RecorderProcess:
        """A ``Recorder`` writing ``path`` under the recording name ``name``, streaming as
        chosen, in a process of its own (``RecorderProcess``: the live loop never waits for
        rerun — but in ``lockstep``, where the clock is the simulator's, it waits rather than
        lose cycles)."""
        return RecorderProcess(
            path,
            lossless=lockstep,
            spawn=self.spawn,
            connect_url=self.connect,
            recording_name=name,
        )


class GuardedFile:
    """A binary file whose failed write (the disk full) is said once and ends its writing:
    the link's tlog, so that a full disk never stops the link reading (the bytes written so
    far are discarded with the file at the end, ``RunFiles``).

    :param f: the open binary file.
    :param failed: called once with the reason when a write fails.
    """

    def __init__(self, f: BinaryIO, failed: Callable[[str], None]):
        self.f = f
        self.failed = failed
        self.error: str | None = None

    def write(self, data: bytes) -> int:
        """Write ``data`` (bytes), or nothing once a write has failed; returns the count."""
        if self.error is not None:
            return 0
        try:
            return self.f.write(data)
        except OSError as e:
            self.error = f"cannot write {getattr(self.f, 'name', 'the tlog')} ({e.strerror or e})"
            self.failed(self.error)
            return 0

    def flush(self) -> None:
        """Flush the file (a failure is a failed write)."""
        if self.error is None:
            try:
                self.f.flush()
            except OSError as e:
                self.error = f"cannot write the tlog ({e.strerror or e})"
                self.failed(self.error)

    def close(self) -> None:
        """Close the file; a failure to write its last bytes is a failed write."""
        try:
            self.f.close()
        except OSError as e:
            if self.error is None:
                self.error = f"cannot write the tlog ({e.strerror or e})"
                self.failed(self.error)


class RunFiles:
    """The recording and the tlog of one run.

    :param rrd: the recording's final path.
    :param tlog: the tlog's final path.
    :param make_recorder: builds the ``Recorder`` writing the path it is given.
    :param warn: where the one warning line goes (default: stderr).
    """

    def __init__(
        self,
        rrd: Path,
        tlog: Path,
        make_recorder: Callable[[Path], Recorder | RecorderProcess],
        warn: TextIO | None = None,
    ):
        self.rrd, self.tlog_path = Path(rrd), Path(tlog)
        self.warn = sys.stderr if warn is None else warn
        self.recorder: Recorder | RecorderProcess | None = None
        self.tlog: GuardedFile | None = None
        self.error: str | None = None  # why there is no (complete) recording
        self.events: list[str] = []  # where a failure mid-run is noted (the loop's link events)
        try:
            for p in (self.rrd, self.tlog_path):
                p.parent.mkdir(parents=True, exist_ok=True)
            self.tlog = GuardedFile(part_path(self.tlog_path).open("wb"), self._tlog_failed)
            part_path(self.rrd).open("wb").close()  # the directory takes a file
            self.recorder = make_recorder(part_path(self.rrd))
        except (OSError, RuntimeError, ValueError) as e:
            self._give_up(self.rrd.parent, e)

    def _tlog_failed(self, error: str) -> None:
        """The tlog could not be written mid-run: said once (a line, an event); the link reads
        on, the tlog is deleted at the end."""
        self.events.append(f"tlog dropped: {error}")
        self.warn.write(f"logs: {error}: running without a tlog\n")
        self.warn.flush()

    def _give_up(self, where: Path, error: BaseException | str) -> None:
        """No recording from here: the warning said once, the files closed and deleted."""
        if self.error is None:
            self.error = warning_line(where, error).strip()
            self.warn.write(self.error + "\n")
            self.warn.flush()
        self._close(keep=False)

    def _close(self, keep: bool) -> None:
        """Close both files; rename them to their final names if ``keep``, else delete them.
        An empty tlog is never kept."""
        rec, self.recorder = self.recorder, None
        if rec is not None:
            try:
                rec.close()
            except (RuntimeError, OSError) as e:
                keep = False
                if self.error is None:  # said: the run's recording is lost
                    self.error = warning_line(self.rrd.parent, e).strip()
                    self.warn.write(self.error + "\n")
                    self.warn.flush()
        tlog, self.tlog = self.tlog, None
        tlog_ok = keep
        if tlog is not None:
            tlog.close()
            tlog_ok = keep and tlog.error is None
        for part, final, ok in (
            (part_path(self.rrd), self.rrd, keep),
            (part_path(self.tlog_path), self.tlog_path, tlog_ok),
        ):
            try:
                if ok and part.exists() and (final.suffix != ".tlog" or part.stat().st_size > 0):
                    part.replace(final)
                else:
                    part.unlink(missing_ok=True)
            except OSError:
                with contextlib.suppress(OSError):
                    part.unlink(missing_ok=True)

    def dropped(self, error: str) -> None:
        """The loop dropped the recorder mid-run (``error``, already said): its file is
        deleted at the end, the tlog kept."""
        if self.error is None:
            self.error = error
        rec, self.recorder = self.recorder, None
        if rec is not None:
            rec.abandon()
        with contextlib.suppress(OSError):
            part_path(self.rrd).unlink(missing_ok=True)

    def finish(self, ok: bool) -> tuple[Path | None, Path | None]:
        """Close the run's files: renamed to their final names when the run is ``ok`` (and the
        recording was written to the end), else deleted. Returns the paths kept (None where
        none)."""
        had_recorder = self.recorder is not None
        self._close(keep=ok)
        rrd = self.rrd if ok and had_recorder and self.rrd.exists() else None
        tlog = self.tlog_path if ok and self.tlog_path.exists() else None
        return rrd, tlog


def open_run_files(
    record: bool,
    paths: Callable[[], tuple[Path, Path]],
    make_recorder: Callable[[Path], Recorder | RecorderProcess],
) -> RunFiles | None:
    """A run's ``RunFiles``, or None unless ``record``: ``paths()`` gives the recording's and
    the tlog's final paths (it may fail: ``logs/`` under a regular file), ``make_recorder``
    builds the recorder for the path it is given. A directory that cannot be written is one
    warning line on stderr and a run without them."""
    if not record:
        return None
    try:
        rrd, tlog = paths()
    except OSError as e:  # logs/ cannot be made (under a regular file, read-only)
        where = Path(e.filename) if getattr(e, "filename", None) else Path("logs")
        sys.stderr.write(warning_line(where, e))
        return None
    return RunFiles(rrd, tlog, make_recorder)


def attach_run_files(loop, files: RunFiles | None) -> None:
    """Wire the ``loop`` to its ``files``: a recorder it drops mid-run (it could not be
    written) has its file deleted, and a tlog that fails is noted in the link's events."""
    if files is not None:
        loop.on_recording_error = files.dropped
        files.events = loop.link.events


__all__ = [
    "GuardedFile",
    "RecordingError",
    "RunFiles",
    "Viewer",
    "attach_run_files",
    "open_run_files",
    "part_path",
    "warning_line",
]
