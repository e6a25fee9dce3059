"""Where an encounter sat in the paper's plane when the advisory engaged: vehicle 2 in vehicle
1's body frame (x right, y ahead) in units of R1 = V1/ω1max, and the heading difference θ
(``advisor.physical.encounter.nondimensional``), from the scenario's straight flight up to
the engagement (the encounter model's vehicles fly straight until they are commanded).
"""

from __future__ import annotations

import math

#: The row's keys of the plane (None when the encounter did not engage).
PLANE_KEYS = ("plane_x", "plane_y", "plane_theta_deg", "plane_omega")


def engagement_plane(seed: int, engage_time_s: float | None) -> dict:
    """``{"plane_x", "plane_y", "plane_theta_deg", "plane_omega"}`` of ``random_SEED`` at
    ``engage_time_s`` (s after the start); their values None when it did not engage.

    :param seed: the encounter's seed.
    :param engage_time_s: the first engagement's time, s after the start, or None.
    """
    if engage_time_s is None:
        return dict.fromkeys(PLANE_KEYS)
    from advisor.physical.encounter import Track, nondimensional
    from sim.scenarios import random_scenario

    sc = random_scenario(seed)
    config = sc.config()

    def track(s) -> Track:
        c = math.radians(s.course_deg)
        t = engage_time_s
        return Track(
            sysid=s.sysid,
            time_s=t,
            north_m=s.north_m + s.speed_mps * math.cos(c) * t,
            east_m=s.east_m + s.speed_mps * math.sin(c) * t,
            alt_m=s.alt_m,
            climb_mps=0.0,
            speed_mps=s.speed_mps,
            course=c,
            turn_rate=0.0,
            airframe=config.airframe_of(s.sysid),
        )

    nd = nondimensional(track(sc.starts[0]), track(sc.starts[1]))
    return {
        "plane_x": nd.x,
        "plane_y": nd.y,
        "plane_theta_deg": math.degrees(nd.theta),
        "plane_omega": nd.omega,
    }
