"""What the advisor says in STATUSTEXT, in plain words a pilot reads at a glance (≤ 50
characters, MAVLink's limit): which way each vehicle turns, by its system id, and the miss.

    PA V1 turn LEFT, V2 turn RIGHT, miss 119 m     (engage)
    PA switch: V1 RIGHT V2 RIGHT                   (switch)
    PA V2 fly straight now                         (the slower vehicle's switch, ν ≠ 1)
    PA V1 not complying: V2 turn RIGHT alone       (a partner that does not comply)
    PA clear of conflict: resume mission           (release)
    PA no advisory V1-V2: speed ratio 0.43         (a refusal in front of a conflict)
"""

from __future__ import annotations

import re

from advisor.physical.advisory import Advisory
from advisor.physical.airframes import Recovery
from advisor.physical.alone import SENSE_WORDS

_WORD = {"L": "LEFT", "R": "RIGHT"}
_RECOVERY = {
    Recovery.PREVIOUS_MODE: "previous mode",
    Recovery.RESUME_MISSION: "resume mission",
    Recovery.STAY: "stay in GUIDED",
}


def turns(adv: Advisory) -> list[tuple[int, str]]:
    """Each vehicle's turn in the advisory's strategy, reference first: (system id, word).

    :param adv: an advisory with a strategy and the two tracks (the reference flies the
        strategy's first letter).
    :returns: [(sysid, "LEFT" or "RIGHT")] for both vehicles, or [] without a strategy.
    """
    if adv.strategy is None and adv.alone is not None and adv.alone.sense is not None:
        return [(adv.alone.sysid, SENSE_WORDS[adv.alone.sense])]
    if adv.strategy is None or len(adv.tracks) < 2:
        return []
    letters = adv.strategy.value
    return [(t.sysid, _WORD[letters[i]]) for i, t in enumerate(adv.tracks[:2])]


def engage_text(adv: Advisory) -> str:
    """The engage announcement, e.g. "PA V1 turn LEFT, V2 turn RIGHT, miss 119 m".

    :param adv: the engaging advisory (strategy, tracks, predicted miss in m).
    """
    words = ", ".join(f"V{s} turn {w}" for s, w in turns(adv)) or f"engage {adv.label}"
    if adv.alone is not None:
        words += " alone"
    miss = "" if adv.predicted_miss_m is None else f", miss {adv.predicted_miss_m:.0f} m"
    return f"PA {words}{miss}"[:50]


def switch_text(adv: Advisory) -> str:
    """The switch announcement, e.g. "PA switch: V1 RIGHT V2 RIGHT".

    :param adv: the advisory that switched (its new strategy and the tracks).
    """
    return ("PA switch: " + " ".join(f"V{s} {w}" for s, w in turns(adv)))[:50]


def straight_text(adv: Advisory) -> str:
    """The unequal-speed switch announcement, e.g. "PA V2 fly straight now".

    :param adv: the advisory that sent a vehicle straight (its ``straight_sysid``).
    """
    return f"PA V{adv.straight_sysid} fly straight now"[:50]


def noncompliance_text(adv: Advisory) -> str:
    """The re-plan announcement, e.g. "PA V1 not complying: V2 turn RIGHT alone".

    :param adv: the advisory that found a vehicle not complying (its ``noncompliant``, and
        the one-sided plan, if any).
    """
    who = adv.noncompliant[-1].sysid if adv.noncompliant else "?"
    words = ", ".join(f"V{s} turn {w}" for s, w in turns(adv)) or "no command left"
    return f"PA V{who} not complying: {words}"[:50]


def release_text(recovery: Recovery) -> str:
    """The release announcement, e.g. "PA clear of conflict: resume mission".

    :param recovery: the recovery action both vehicles take.
    """
    return f"PA clear of conflict: {_RECOVERY.get(recovery, str(recovery))}"[:50]


_TOO_SLOW = re.compile(r"vehicle (\d+): ground speed (\S+) m/s is below")
_RATIO = re.compile(r"speed ratio (\S+)")


def no_advisory_text(adv: Advisory, sysids) -> str:
    """The announcement of a conflict the advisor cannot advise on, e.g. "PA no advisory
    V1-V2: speed ratio 0.43", "PA no advisory V1-V2: V2 too slow (0.3 m/s)", "PA no advisory
    V1-V2: stale data from V2", or the advisory's error cut to fit.

    :param adv: the refusing advisory (its ``error``, or its ``stale`` vehicles).
    :param sysids: the pair's system ids.
    """
    head = "PA no advisory " + "-".join(f"V{s}" for s in sorted(sysids)) + ": "
    err = adv.error or ""
    if (m := _RATIO.search(err)) is not None:
        why = f"speed ratio {float(m.group(1)):.2f}"
    elif (m := _TOO_SLOW.search(err)) is not None:
        why = f"V{m.group(1)} too slow ({m.group(2)} m/s)"
    elif not err and adv.stale:
        why = "stale data from " + ",".join(f"V{s}" for s in adv.stale)
    else:
        why = err
    return (head + why)[:50]
