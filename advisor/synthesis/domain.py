"""The supported input domain of ``optimal.solve`` and the batch error codes.

Non-dimensional, as in the paper: ranges in R1 = V1/ω1max, times in 1/ω1max, ω = ω2max/ω1max,
ν = V2/V1. ``optimal`` re-exports every name here; import them from there.
"""

#: Supported ω range (relabeling maps ω to 1/ω, so the range is symmetric).
OMEGA_MIN = 1e-3
OMEGA_MAX = 1e3
#: Largest supported initial range, in units of R1.
RANGE_MAX = 1e6
#: Horizon of the root search, non-dimensional time (never reached in the supported range).
T_MAX = 1e7

# Batch error codes (``BatchSolution.error``); 0 means solved.
E_OK = 0
E_NONFINITE = 1
E_OMEGA = 2
E_ZERO_RANGE = 3
E_RANGE = 4
E_DIVERGING = 5
E_NO_ROOT = 6
E_TIE_TOL = 7
E_SPEED_RATIO = 8

#: Speed ratios ν = V2/V1 for which the physical advisory is given. The paper proves constant
#: max-rate turns optimal for equal speeds only; at ν ≠ 1 each strategy's miss is still exact
#: for what is commanded, but a better control may exist. Measured by brute force
#: (studies/speed_ratio_shortfall.py, tests/test_speed_ratio.py) on conflict geometries: inside
#: this range the shortfall is confined to crossing angles below 90° — up to 44 % for nearly
#: parallel, slowly closing (overtaking) starts, where a gentler turn reaches the closest approach
#: farther apart, up to 15 % at 5-45° (ν = 0.9); at 90° and beyond none was found. At ν = 0.8 a
#: switching control wins by 8.6 % at θ = 98°, so beyond this range ``solve`` refuses. The range
#: is symmetric because relabeling maps ν to 1/ν.
SPEED_RATIO_MIN = 0.9
SPEED_RATIO_MAX = 1.0 / 0.9
SPEED_RATIO_MESSAGE = (
    "speed ratio {nu:.4g} is outside [0.9, 1.111]: constant max-rate turns are the paper's "
    "optimum for equal speeds only, and beyond about 10 % speed difference better turns exist "
    "even in ordinary crossing geometries (brute-force search), so no advisory is given"
)

ERROR_MESSAGES: dict[int, str] = {
    E_NONFINITE: "an input is NaN or infinite",
    E_OMEGA: f"omega must be in [{OMEGA_MIN:g}, {OMEGA_MAX:g}]",
    E_ZERO_RANGE: "r = 0: the two vehicles are at the same point",
    E_RANGE: f"range sqrt(x^2 + y^2) exceeds {RANGE_MAX:g} turn radii",
    E_DIVERGING: "diverging start: the range rate at t = 0 is >= 0, no maneuver is needed",
    E_NO_ROOT: "no closest approach found within the search horizon",
    E_TIE_TOL: "tie tolerance must be finite and >= 0",
    E_SPEED_RATIO: "speed ratio outside the supported range [0.9, 1.111]",
}
