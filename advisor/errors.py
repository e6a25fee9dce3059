"""Errors raised by the advisor. Every one carries a message fit for one line on stderr."""

from __future__ import annotations


class AdvisorError(ValueError):
    """Base class: the input or the request cannot give a trustworthy answer."""


class InvalidInputError(AdvisorError):
    """A number is NaN, infinite or outside the range the model supports."""


class DivergingStartError(AdvisorError):
    """The range is not decreasing at t = 0, so no maneuver is needed (condition (3))."""


class NoClosestApproachError(AdvisorError):
    """The root search found no closest approach within its bounds (should not happen)."""


class ContinuationError(AdvisorError):
    """The dispersal-curve or triple-point continuation could not reach the requested point."""


class ConfigError(AdvisorError):
    """The airframe file is missing, unreadable or holds an invalid value."""


class FormatError(AdvisorError):
    """A file is not in the format it should be in, or a value cannot be written in it."""
