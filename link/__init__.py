"""The MAVLink boundary: the only package that imports pymavlink. It carries what ``advisor``
decided and never decides strategy itself.

- ``mavlink``: pymavlink set up for MAVLink 2, endpoint strings, packing as an identity,
  receiving datagrams without one bad datagram swallowing the next.
- ``telemetry``: GLOBAL_POSITION_INT, ATTITUDE, SYSTEM_TIME, HEARTBEAT into ``VehicleState``.
- ``pair``: ``PairLink``, both vehicles: streams, commands, mode changes, announcements, tlog.
- ``commands``: a command as the autopilot takes it (ArduPlane's roll-only attitude mask; a
  copter's velocity target turning at the commanded rate, ``CourseKeeper``).
- ``modes``: ArduPilot's custom mode numbers per airframe kind (GUIDED, AUTO).
- ``announce``: ``Severity`` and ``ThreatLevel``, MAVLink's STATUSTEXT and COLLISION levels.
- ``logread``: a tlog (framed by ``advisor.formats.tlog``) as decoded messages; its vehicles.
- ``errors``: ``LinkError`` and ``EndpointError``.
"""
