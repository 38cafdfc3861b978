"""Columns of the phase table (one row per phase; docs/METHOD.md §1).

Kept free of numpy and numba so that the scene checks (physics/effects.py)
can name a column without importing the compiled layers: bad input must be
refused before the engine is loaded (tests/cli/test_cli_errors.py).
physics/eos.py re-exports these names; compiled code reads them as constants.
"""
RHO0, C0, GAMMA, PREF, KCOEF, PMIN, DLIM, PBG, MRAT, WAPP, WFO = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10
N_EOS_COLUMNS = 11
