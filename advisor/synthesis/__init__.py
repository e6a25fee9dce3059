"""The paper's mathematics: the optimal-turn synthesis of Tarnopolskaya & Fulton.

States in the paper's non-dimensional units in, strategies, curves and arrays out. Nothing here
imports the physical layer (``advisor.physical``), the link, the simulator or a logger.

- ``strategies``: the four constant max-rate turn pairs RR, LL, RL, LR;
- ``kinematics``: the closed-form constant-rate arc, the one numpy propagator of the project;
- ``closest_approach``: the compiled, certified first-closest-approach kernel and the tie-break;
- ``optimal``: ``solve`` and ``solve_batch`` (Section VI's rule), within ``domain``'s limits;
- ``dispersal``: dispersal curves and the triple point (Section V), the public surface, each
  point checked by ``optimal``; built on ``curves`` (curve names and result records), ``loci``
  (the loci of starts (11), (14)-(15) and Newton on (17)-(23)) and ``continuation`` (following
  them in ω and r_T);
- ``diagram``: the synthesis diagram (Figures 2-4, 6, 7) as arrays.

Units are the paper's: lengths in R1 = V1/ω1max, times in 1/ω1max, angles in radians.
"""
