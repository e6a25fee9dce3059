"""File formats, in one place (Skyfield's ``iokit`` idea): every file the project reads or
writes is parsed or produced here, so the mathematics and the physical advisory only ever see
typed values.

- ``airframe_file``: the airframe TOML (airframes, ``[vehicles]``, ``[alerting]``) and the
  packaged defaults ``default_airframes.toml``;
- ``snapshot_json``: the two-vehicle snapshot JSON of ``pairadvisor advise`` (degrees to
  radians at the edge);
- ``batch_csv``: the x,y,theta,omega CSV of ``pairadvisor solve --batch``, read in chunks;
- ``tlog``: telemetry logs, [uint64 big-endian unix µs][MAVLink packet]…: the writer, and a
  resynchronising reader that frames packets by their headers (decoding is ``link``'s).
"""
