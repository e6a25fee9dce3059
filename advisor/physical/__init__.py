"""The physical advisory: from two vehicles' telemetry to an alerting state and a command each.

SI units and radians inside; it uses the synthesis (``advisor.synthesis``), never the other way
round, and it touches no socket, file or logger.

- ``airframes``: airframe, vehicle and alerting settings (types);
- ``geodesy``: WGS-84 to a local tangent plane;
- ``encounter``: ``VehicleState`` (the link's boundary type), tracks, the paper's units;
- ``roll_in``: how a turn command bites (latency, roll-in) as piecewise-constant rates;
- ``paths``: predicted paths under each strategy;
- ``outcomes``: each strategy's ideal and predicted (roll-in) miss, in metres;
- ``detection``: the conflict test (straight-line closest approach, vertical separation);
- ``freshness``: the stale-data policy;
- ``last_moment``: the longest wait before commanding;
- ``choice``: the paper's rule, the engagement choice, the committed strategy's hysteresis;
- ``release``: when to let go, and the way back;
- ``advisory``: the ``Advisor`` (alerting state machine), the steps above in order.
"""
