"""The link's trust, as a run sets it up: the MAVLink 2 signing key (``--signing-key`` or
the airframe file's ``[link] signing_key``), whether signing is required, and each vehicle's
configured airframe kind (what its state carries follows it, never a HEARTBEAT's claim)."""

from __future__ import annotations

from dataclasses import dataclass

from advisor import AdvisorError
from advisor.physical.airframes import Config


@dataclass(frozen=True)
class Signing:
    """What the command line asked for.

    :param key_file: the key's file (``--signing-key``), or None: the airframe file's.
    :param require: ``--require-signing``: reject unsigned, MAVLink 1, wrong-key and replayed
        frames.
    """

    key_file: str | None = None
    require: bool = False


@dataclass(frozen=True)
class Trust:
    """The key read (before any file of the run is made) and what to tell the link.

    :param config: the airframes (kinds, and the ``[link]`` key's file).
    :param key_file: the key's file, or None for no signing.
    :param key: its 32 bytes, or None.
    :param require: reject unsigned frames.
    """

    config: Config
    key_file: str | None
    key: bytes | None
    require: bool

    @classmethod
    def of(cls, config: Config, signing: Signing | None) -> Trust:
        """The trust of a run of ``config`` with ``signing`` (None: the airframe file's key, not
        required). Raises ``SigningError`` for an unreadable key or one not 32 bytes long,
        ``AdvisorError`` when signing is required without a key.

        :param config: the airframes.
        :param signing: the command line's choice.
        """
        from link.signing import read_key

        signing = signing or Signing()
        path = signing.key_file if signing.key_file is not None else config.signing_key_file
        if path is None and signing.require:
            raise AdvisorError(
                "--require-signing needs a key: --signing-key FILE or [link] signing_key"
            )
        key = None if path is None else read_key(path)
        return cls(config, path, key, signing.require)

    def apply(self, link) -> None:
        """Tell ``link`` (a ``link.pair.PairLink``) the vehicles' kinds and, with a key, to
        sign what it sends and check what it receives.

        :param link: the loop's link.
        """
        link.set_kinds({s: self.config.airframe_of(s).kind for s in self.config.vehicles})
        if self.key is not None:
            link.use_signing(self.key, require=self.require)
