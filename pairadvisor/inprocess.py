"""One encounter in one process and one thread, no sockets and no subprocess: the same
``AdvisoryLoop`` (lockstep, its own ``run``) and the same simulator (``sim.stepped``, the
``SimServer`` of ``python -m sim --fast``), talking MAVLink 2 over an in-memory pair of datagram
queues (``link.memory``, endpoint ``mem:NAME``).

Why a transport and not a shortcut: the packets are the same bytes, encoded and decoded by the
same pymavlink code, through the same telemetry checks, stream negotiation, mode changes and
TIMESYNC handshake as over UDP, so the same seed gives the same encounter on both paths (the
tests compare the summaries). What goes is the socket, the process start (~1 s of imports per
encounter), the ``select`` waits and the recording (off unless asked for elsewhere).

The driver alternates: the loop's ``run`` calls its ``stop`` callback once per pass, and that
callback is the simulator's ``advance`` (step once the tick is answered); the loop's own reads
first let the simulator ``service`` what it was sent (so that the streams settle at one
instant, as they do between two processes).
"""

from __future__ import annotations

import itertools
import json
import os
from collections.abc import Mapping

from .loop import AdvisoryLoop
from .results import EncounterResult
from .runs import RunError, _encounter, scenario_of
from .trust import Signing

_names = itertools.count()


def simulate_inprocess(
    scenario_name: str,
    *,
    faults: str | None = None,
    seed: int = 0,
    duration: float | None = None,
    signing: Signing | None = None,
    alerting: Mapping[str, object] | None = None,
) -> EncounterResult:
    """One lockstep encounter in this process, as ``runs.simulate(..., fast=True,
    record=False)`` flies it over UDP.

    ``scenario_name``: a named scenario or ``random_SEED``; ``faults`` and ``seed``: the
    simulator's; ``duration`` (s): overrides the scenario's; ``signing``: both sides' key
    (``pairadvisor.trust``); ``alerting``: the advisor's ``AlertSettings`` fields to change
    from the scenario's (e.g. ``{"robust_engagement": True}``). Returns the advisor's account
    and the simulator's truth. Raises ``RunError`` for an unknown scenario or bad faults."""
    from sim.errors import SimError
    from sim.faults import FaultSpecError
    from sim.stepped import SteppedSim

    scenario, config, trust = scenario_of(scenario_name, signing, alerting)
    name = f"eval-{os.getpid()}-{next(_names)}"
    loop = AdvisoryLoop(config, [f"mem:{name}"], fast=True)
    trust.apply(loop.link)
    try:
        sim = SteppedSim(
            scenario,
            f"mem:{name}",
            faults=faults,
            seed=seed,
            duration_s=duration,
            signing_key=trust.key,
        )
    except (FaultSpecError, SimError) as e:
        loop.link.close()
        raise RunError(f"simulator failed: {e}") from None
    # the stream negotiation's timeouts run on the wall (a round trip, ``link.streams``); here
    # a read is the only thing that takes time: 10 ms of its clock per read of the link, so a
    # lost answer is asked again after 100 reads, not after a second of busy waiting
    reads = itertools.count()
    loop.link.streams.clock = lambda: next(reads) * 0.01

    def service() -> None:
        next(reads)
        sim.service()

    loop.link.conns[0].on_receive = service
    try:
        summary = loop.run(idle_timeout_s=30.0, stop=sim.advance)
    except SimError as e:
        raise RunError(f"simulator failed: {e}") from None
    # the truth as the process prints it (JSON: the same floats, lists and string keys)
    truth = json.loads(json.dumps(sim.summary()))
    return _encounter(scenario, config, summary.to_dict(), truth, (None, None))
