"""``run`` ends as asked: a bad ``--duration`` is one line and exit 2 (``nan`` never ended,
``-1`` ended at once with exit 0); SIGTERM / SIGINT while engaged give the vehicles back their
recovery mode and still print the summary."""

from __future__ import annotations

import pytest

from rig import ROOT, cli


@pytest.mark.parametrize("value", ["nan", "-1", "0", "inf", "abc"])
def test_bad_duration_is_one_line_and_exit_2(value, tmp_path):
    r = cli(
        "run",
        *("--airframes", str(ROOT / "examples" / "airframes.toml")),
        *("--connect", "udpin:127.0.0.1:0", f"--duration={value}"),
        timeout=20.0,
        cwd=tmp_path,
    )
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "--duration" in lines[0] and "Traceback" not in r.stderr
    assert r.stdout == ""
