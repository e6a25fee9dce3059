"""File formats, in one place (Skyfield's ``iokit`` idea): every file the project reads or
writes is parsed or produced here, so the mathematics and the physical advisory only ever see
typed values.

- ``airframe_file``: the airframe TOML (airframes, ``[vehicles]``, ``[alerting]``) and the
  packaged defaults ``default_airframes.toml``;
- ``snapshot_json``: the two-vehicle snapshot JSON of ``pairadvisor advise`` (degrees to
  radians at the edge);
- ``batch_csv``: the x,y,theta,omega CSV of ``pairadvisor solve --batch``, read in chunks.
"""
