"""The supported input domain of ``optimal.solve`` and the batch error codes.

Non-dimensional, as in the paper: ranges in R1 = V1/ω1max, times in 1/ω1max, ω = ω2max/ω1max,
ν = V2/V1. ``optimal`` re-exports every name here; import them from there.
"""

#: Default tie tolerance on the miss distance: numerical noise (the kernel resolves r_T to
#: about 1e-15 and the dispersal continuation to about 1e-12), so the tie-break applies on the
#: dispersal curves and nowhere else. The physical layer sets a practical one.
DEFAULT_TIE_TOL = 1e-9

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

#: Speed ratios ν = V2/V1 for which ``solve`` and the physical advisory answer. At ν ≠ 1 the
#: strategy family is the four max-rate pairs, each with the slower vehicle's optional switch to
#: straight flight at an optimised time (Maurer, Tarnopolskaya & Fulton 2012 for equal turn
#: rates; for unequal ones the brute-force study in docs/unequal_speeds.md). That family was
#: checked against a 6-segment brute force over this range and ω in [1/8, 8]; beyond it
#: nothing has been checked, so ``solve`` refuses. Symmetric because relabeling maps ν to 1/ν.
SPEED_RATIO_MIN = 0.25
SPEED_RATIO_MAX = 4.0
SPEED_RATIO_MESSAGE = (
    "speed ratio {nu:.4g} is outside [0.25, 4]: the strategy family (max-rate turns, the slower "
    "vehicle possibly switching to straight flight) is checked against a brute-force search "
    "only there, so no strategy is chosen"
)

ERROR_MESSAGES: dict[int, str] = {
    E_NONFINITE: "an input is NaN or infinite",
    E_OMEGA: f"omega must be in [{OMEGA_MIN:g}, {OMEGA_MAX:g}]",
    E_ZERO_RANGE: "r = 0: the two vehicles are at the same point",
    E_RANGE: f"range sqrt(x^2 + y^2) exceeds {RANGE_MAX:g} turn radii",
    E_DIVERGING: "diverging start: the range rate at t = 0 is >= 0, no maneuver is needed",
    E_NO_ROOT: "no closest approach found within the search horizon",
    E_TIE_TOL: "tie tolerance must be finite and >= 0",
    E_SPEED_RATIO: "speed ratio outside the supported range [0.25, 4]",
}
