"""Positions in the plain arrays that carry settings, counters and accumulators in and out of
the kernels. Python fills and reads them by these names only, so the two sides cannot drift.
"""

# Float settings, cfg[...]; TANGENT_RTOL: the tangent vectors' rtol in the error norm (0: RTOL)
(RTOL, ATOL, H_INIT, H_MAX, H_MIN, ESCAPE_NORM, SECTION_VALUE, STICK_THRESHOLD, H_FIXED, TANGENT_RTOL,
 N_CFG) = range(11)

# Integer settings, icfg[...]; MONODROMY: 1 = the tangent vectors are not re-orthonormalised (they
# stay the columns of the fundamental matrix, for the monodromy of a cycle), 0 = QR every step
(N_TANGENT, MAX_STEPS, SECTION_INDEX, SECTION_DIRECTION, TANGENT_IN_ERROR, CONTROLLER, FAMILY,
 NEED_DIVERGENCE, SWITCHING, MONODROMY, N_ICFG) = range(11)

# Controllers
CTRL_PI, CTRL_FIXED, CTRL_PAPER = 0, 1, 2
# Step families
FAMILY_ERK, FAMILY_ROSENBROCK, FAMILY_EXACT = 0, 1, 2
# Section directions (SECTION_INDEX < 0 disables sections)
DIR_DOWN, DIR_UP, DIR_BOTH = -1, 1, 0

# Counters, stats[...] (int64, accumulated over successive calls)
# (N_STICK_ONSETS + i: the stick phases contact i began while accumulating; the exact model)
(N_STEPS, N_REJECTED, N_RHS, N_JAC, N_CROSSINGS, N_STORED, N_DECOMP, N_STICK_ONSETS) = range(8)
MAX_CONTACTS = 2             # friction contacts a system may have (stick-onset counters, stick times)
N_STATS = N_STICK_ONSETS + MAX_CONTACTS

# Controller state carried between calls, cstate[...]; C_FAMILY: 1 + the family of the last
# step of a switching run (0: not started), C_SWITCH_COUNT: consecutive steps calling for the other,
# C_H_ACC, C_ERR_ACC: step and error of the last accepted step (the predictive controller)
(C_H, C_ERR_OLD, C_FAMILY, C_SWITCH_COUNT, C_H_ACC, C_ERR_ACC, N_CSTATE) = range(7)

# Accumulators over the averaging time, acc[...] (only while accumulating)
(ACC_TIME, ACC_TRACE, ACC_STICK0, ACC_STICK1, ACC_LOG0) = range(5)

# Status of a point's computation, the one table of codes and names: OK..NONFINITE are returned
# by every kernel; MAX_WALL (run_orbit's wall-clock limit) and ERROR (an exception in the point)
# are set in Python. Atlases store the code (int8, CF flags named by STATUS_NAMES): a status is
# only ever appended, so stored codes keep their meaning.
STATUS_NAMES = ("ok", "escaped", "max_steps", "step_underflow", "nonfinite", "max_wall", "error")
(OK, ESCAPED, MAX_STEPS_REACHED, STEP_UNDERFLOW, NONFINITE, MAX_WALL, ERROR) = range(len(STATUS_NAMES))
