"""The layout of the contact buffers shared by the contact kernels (column and entry
indices; see :mod:`dfem.mechanics.kernels.contacts` for what each holds)."""

# ci columns
CI_NODE, CI_EDGE, CI_MAT, CI_FSTEP = 0, 1, 2, 3
# cp columns
CP_KN, CP_KS, CP_C, CP_TAN, CP_T, CP_TANR, CP_GAP0, CP_LW = 0, 1, 2, 3, 4, 5, 6, 7
CP_GI, CP_GII = 8, 9
CP_SIZE = 10
# cs columns
CS_SN, CS_TAU, CS_XI, CS_US, CS_FTIME, CS_FX, CS_FY, CS_UN = 0, 1, 2, 3, 4, 5, 6, 7
CS_D, CS_UPN, CS_DN = 8, 9, 10
#: an unbonded contact's gap offset [m], added to its gap and relaxing to 0 (a tributary
#: length gained at a rebuild, :func:`dfem.mechanics.kernels.detection.keep_force`)
CS_OFF = 11
CS_SIZE = 12
# cm columns
CM_BONDED, CM_MODE, CM_FAIL = 0, 1, 2
# params (float64) entries
P_DT, P_TIME, P_SKIN, P_WFRIC, P_EREL, P_PAR, P_REMOVE = 0, 1, 2, 3, 4, 5, 6
#: 0: each contact point's force is its own traction times its tributary length (springs
#: lumped at the nodes, the trapezoid rule along an interface); 1: the consistent
#: integration of the traction interpolated linearly between neighbouring points
#: (:func:`consistent_forces`)
P_CONS = 7
P_SIZE = 8
# ctr (int64) entries
C_COUNT, C_FLAG, C_STEP, C_NTEN, C_NSHEAR, C_EVENTS = 0, 1, 2, 3, 4, 5
C_SIZE = 8
FLAG_REBUILD = 1
