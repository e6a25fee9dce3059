"""Errors raised by the simulator, one base class under the project's own (one-line messages)."""

from __future__ import annotations

from advisor.errors import AdvisorError


class SimError(AdvisorError):
    """The simulator cannot run as asked (bad options, endpoints, no advisor in lockstep)."""


class FaultSpecError(SimError):
    """A ``--faults`` string that cannot be parsed (names the item)."""


class VehicleSpecError(SimError):
    """An airframe table the simulator cannot fly (names the airframe and the key)."""
