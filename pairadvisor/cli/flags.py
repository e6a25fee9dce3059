"""The one flag scheme of the command line (issue 13), and its deprecated old spellings.

- ``--mavlink ENDPOINT``: a MAVLink endpoint (``run``: one per vehicle link; ``sim``: where the
  vehicles talk). Old: ``run --connect``, ``sim --out``.
- ``--save FILE``: the one file a command writes (the .rrd). Old: ``replay --out``,
  ``diagram --out``.
- ``--spawn`` (spawn a rerun viewer) and ``--viewer [URL]`` (stream to a running one). Old:
  ``demo --connect [URL]``, ``run --rerun-connect [URL]``.
- ``--json``: one JSON object on stdout (``JSON_HELP``).

An old spelling keeps working for one release: hidden from ``--help`` (``argparse.SUPPRESS``),
it stores where the new one does and prints one warning line on stderr, e.g.
``pairadvisor: --out is deprecated, use --save``.
"""

from __future__ import annotations

import argparse
import sys

#: What ``--json`` does, said in every ``--help`` that has it.
JSON_HELP = (
    "print one JSON object on stdout (the summary) instead of text; "
    "anything else (progress, warnings) goes to stderr"
)


def warn_deprecated(old: str, new: str) -> None:
    """The one warning line of a deprecated spelling ``old`` of the option ``new``."""
    sys.stderr.write(f"pairadvisor: {old} is deprecated, use {new}\n")
    sys.stderr.flush()


def _deprecated(base: type[argparse.Action], new: str) -> type[argparse.Action]:
    """An action of ``base``'s kind (store, append, store_const...) that warns first."""

    class Deprecated(base):
        def __call__(self, parser, namespace, values, option_string=None):
            warn_deprecated(option_string, new)
            super().__call__(parser, namespace, values, option_string)

    return Deprecated


_ACTIONS = {
    None: argparse._StoreAction,
    "store": argparse._StoreAction,
    "append": argparse._AppendAction,
    "store_true": argparse._StoreTrueAction,
}


def deprecated_alias(
    p: argparse.ArgumentParser | argparse._ArgumentGroup,
    old: str,
    new: str,
    *,
    dest: str,
    **kwargs,
) -> None:
    """Add ``old``, a deprecated spelling of the option ``new``, to the parser (or group) ``p``:
    hidden from ``--help``, stored in ``dest`` like the new one, a warning when used.

    :param p: the parser or argument group.
    :param old: the old option string, e.g. ``"--out"``.
    :param new: the option to use instead, named in the warning, e.g. ``"--save"``.
    :param dest: the namespace attribute the new option stores in.
    :param kwargs: the new option's ``action``, ``nargs``, ``const``, ``type``, ``metavar``.
    """
    action = _ACTIONS[kwargs.pop("action", None)]
    p.add_argument(
        old, dest=dest, action=_deprecated(action, new), help=argparse.SUPPRESS, **kwargs
    )


def epilog(*examples: str, note: str = "") -> str:
    """A ``--help`` epilog: ``examples`` (command lines, one each) and an optional ``note``."""
    text = "examples:\n" + "".join(f"  {e}\n" for e in examples)
    return text + (f"\n{note}\n" if note else "")


#: The help formatter of every subcommand: the epilog's examples keep their lines.
FORMATTER = argparse.RawDescriptionHelpFormatter
