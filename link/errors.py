"""Errors raised by the MAVLink boundary, one base class under the advisor's own."""

from __future__ import annotations

from advisor.errors import AdvisorError


class LinkError(AdvisorError):
    """Base class: the link cannot be set up or used as asked (a one-line message)."""


class EndpointError(LinkError):
    """An endpoint string that is not one of the accepted forms, or that cannot be opened."""
