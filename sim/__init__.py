"""Simulated MAVLink vehicles that behave like ArduPilot (Plane, Copter), in pairs (or three
or four: ``sim.options.MANY_NAMES``).

The simulator is the advisor's test bench: its truth is computed independently of the
advisor's model (own vehicle description, own equations of motion, integrated numerically).
It never imports ``pairadvisor``.

Modules:

- ``vehicle_spec``: the simulated airframe (``VehicleSpec``, SI units) and the simulator's own
  reader of airframe-table TOML text;
- ``dynamics``: ``VehicleModel``, one vehicle's equations of motion integrated by RK4 (a
  multirotor's velocity controlled apart from its yaw, as ArduCopter's GUIDED does);
- ``targets``: GUIDED targets read by ArduPilot's own rules (ArduPlane's attitude type mask,
  ArduCopter's velocity + acceleration + yaw rate);
- ``guided``: GUIDED without a target in force (ArduPlane loiters round where it entered
  GUIDED at the spec's ``loiter_radius_m``, by the simulator's own guidance law; ArduCopter
  stops) and the 3 s lapse of a target;
- ``vehicle``: ``SimVehicle``, a ``VehicleModel`` as a MAVLink 2 system (modes, GUIDED
  targets, AUTO missions, telemetry streams), without sockets;
- ``compliance``: a partner that does not comply (GUIDED refused, its targets ignored or
  flown mirrored: the faults ``refuse_guided``, ``no_turn``, ``wrong_way``);
- ``replies``: the messages sent once on request (AUTOPILOT_VERSION, HOME_POSITION);
- ``scenarios``: the named encounters and seeded random ones;
- ``faults``: the ``--faults`` string: seeded downlink faults (loss, latency, reordering,
  dropout, GPS noise, garbage) and the vehicle's own (clock, mode, disarmed, compliance);
- ``server``: the pair as a process on UDP/TCP endpoints, real time or lockstep;
- ``options``: the command-line options and scenario names (light: no pymavlink, no numba);
- ``__main__``: ``python -m sim``.
"""
