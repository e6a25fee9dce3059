"""The simulator's telemetry is packed without pymavlink's message objects (sim.frames.Frame)
and its physics is compiled (sim.dynamics_kernel), with the same bytes out as before.

(a) Whole lockstep runs in process (``pairadvisor.inprocess``, the ``mem:`` endpoint): every
    datagram the simulator's end writes, length and bytes in order, hashed, against the hashes
    of the code before both changes (commit b7f9ae1 for the runs without faults; 2483981 for
    those with, after the simulator's faults got generators of their own; each run from
    ``git archive`` of that commit in a directory of its own with the same recorder: a fixed
    wing and a multirotor, a copter pair, seeded loss, latency, reordering, GPS noise,
    garbage, a clock error, a dropout and a partner flying its targets mirrored), so that the
    streams' order, the faults' random draws and every field's value are covered, not only
    the packing.
(b) ``Frame.pack`` against pymavlink's ``Identity.pack`` for each telemetry message, random
    field values, all-zero payloads (MAVLink 2 keeps one byte) and the sequence's wrap.
"""

from __future__ import annotations

import hashlib
import random

import pytest

from link import memory
from link.mavlink import Identity, mavlink
from link.signing import sign_outgoing
from pairadvisor.inprocess import simulate_inprocess
from sim import frames

#: (scenario, faults, seed) → (datagrams, sha256) of the simulator's writes before (above).
GOLDEN = {
    ("random_100", None, 100): (
        12137,
        "4f8d74d77ef3805ae294e0309c96409247098bec389959bc84b05b066ed4e4ce",
    ),
    ("quad_switch", None, 0): (
        12060,
        "4350b679718d057ee18310fa9298f86b2d4e9da02f2d22a927e9b44e3d65dba6",
    ),
    (
        "trainer_quad",
        "loss=0.2,latency=0.15,reorder=0.1,gps=1.5,garbage=0.05,clock=-3,2.dropout=10:4",
        7,
    ): (10179, "6e87195a96ce9ac484efaab1e1fddbf8c08b251980991bfa9e8d016c76ee1f24"),
    ("random_4022", "loss=0.188,latency=0.106,gps=1.86,2.wrong_way", 4022): (
        10222,
        "085ebcefc3f7b0666207fdf11628dfbc0c9c10b91979058d140ef7b9b214a17d",
    ),
}


def _record(monkeypatch, scenario: str, faults: str | None, seed: int) -> tuple[int, str]:
    h, count = hashlib.sha256(), [0]
    write = memory.MemoryConnection.write

    def recording(self, data):
        if self.mav.srcSystem != 255:  # the simulator's end (the advisor's is 255)
            h.update(len(data).to_bytes(4, "little"))
            h.update(bytes(data))
            count[0] += 1
        return write(self, data)

    monkeypatch.setattr(memory.MemoryConnection, "write", recording)
    simulate_inprocess(scenario, faults=faults, seed=seed)
    return count[0], h.hexdigest()


@pytest.mark.parametrize("run", list(GOLDEN), ids=[r[0] for r in GOLDEN])
def test_a_whole_run_writes_the_same_bytes_as_before(monkeypatch, run):
    assert _record(monkeypatch, *run) == GOLDEN[run]


FRAMES = {
    frames.HEARTBEAT: lambda r: (
        r.randrange(30),
        r.randrange(20),
        r.randrange(256),
        r.randrange(2**32),
        r.randrange(9),
        3,
    ),
    frames.GLOBAL_POSITION_INT: lambda r: (
        r.randrange(2**32),
        r.randrange(-(2**31), 2**31),
        r.randrange(-(2**31), 2**31),
        r.randrange(-(2**31), 2**31),
        r.randrange(-(2**31), 2**31),
        r.randrange(-32768, 32768),
        r.randrange(-32768, 32768),
        r.randrange(-32768, 32768),
        r.randrange(36000),
    ),
    frames.ATTITUDE: lambda r: (r.randrange(2**32), *(r.uniform(-4, 4) for _ in range(6))),
    frames.VFR_HUD: lambda r: (
        r.uniform(0, 50),
        r.uniform(0, 50),
        r.randrange(360),
        r.randrange(101),
        r.uniform(-100, 1e4),
        r.uniform(-5, 5),
    ),
    frames.SYSTEM_TIME: lambda r: (r.randrange(2**64), r.randrange(2**32)),
    frames.EXTENDED_SYS_STATE: lambda r: (r.randrange(5), r.randrange(5)),
    frames.SYS_STATUS: lambda r: (
        *(r.randrange(2**32) for _ in range(3)),
        r.randrange(1001),
        r.randrange(65536),
        r.randrange(-32768, 32768),
        r.randrange(-128, 101),
        *(r.randrange(65536) for _ in range(6)),
    ),
}


@pytest.mark.parametrize("frame", list(FRAMES), ids=lambda f: f.cls.__name__)
def test_a_frame_is_pymavlinks_packet(frame):
    r = random.Random(frame.msgid)
    fast, slow = Identity(2, 1), Identity(2, 1)
    zeros = tuple(0.0 if isinstance(a, float) else 0 for a in FRAMES[frame](r))
    for i in range(600):  # the sequence wraps twice
        args = zeros if i % 50 == 0 else FRAMES[frame](r)
        a, b = frame.pack(fast, *args), slow.pack(frame.cls(*args))
        assert a == b, (i, args, a.hex(), b.hex())


def test_a_signing_identity_signs_through_pymavlink():
    ident = Identity(1, 1)
    sign_outgoing(ident.mav, bytes(range(32)), link_id=1)
    data = frames.ATTITUDE.pack(ident, 1000, 0.1, 0.0, 0.2, 0.0, 0.0, 0.01)
    assert data[2] & mavlink.MAVLINK_IFLAG_SIGNED and len(data) == 12 + data[1] + 13
