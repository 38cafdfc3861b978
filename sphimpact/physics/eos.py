"""Barotropic equations of state, per phase, in absolute pressure (docs/METHOD.md §1).

    p(rho) = p_ref + K [ (rho/rho0)^gamma - 1 ],  K = rho0 c0^2 / gamma
    c(rho) = c0 (rho/rho0)^((gamma - 1)/2)

A perfect isentropic gas has p_ref = K (p = p0 (rho/rho0)^gamma, p0 = K); a
Tait liquid has gamma = 7 and p_ref = the gas p0, so that both phases are at
rest at the same pressure. Every particle carries a phase id; the constants
of phase k are row k of the phase table ``eos`` (columns below).

Cavitation (the ``cavitation`` effect, docs/METHOD.md §3.6): a phase with a
cavitation pressure p_cav has p(rho) = max(p_Tait(rho), p_cav), the one-fluid
pressure cut-off model (e.g. Liu, Khoo & Xie 2004); column PMIN holds p_cav,
-inf for a phase without it (max(p, -inf) = p: the floor is then inert).

Low dissipation (the ``low_dissipation`` effect, docs/METHOD.md §2.3): column
DLIM holds a liquid's dissipation limiter eta of the acoustic Riemann solver
(Zhang, Hu & Adams 2017), 0 for a phase without it (the full upwind dissipation).

Mass-ratio limit (the ``mass_ratio_limit`` effect, docs/METHOD.md §2.8): column
MRAT holds a phase's largest mass ratio of a same-phase pair that still exchanges
mass (physics/fluxes.py), inf for a phase without it (every pair exchanges).

Wall approach (``numerics.wall_approach_upwind``, docs/METHOD.md §3.2): column
WAPP is 1 when a particle that approaches its own mirror takes the first-order
wall state with ``wall_muscl`` (physics/fluxes.py contact_loop), else 0.

Wall pairs per phase (``phases.<name>.wall_muscl = false``, docs/METHOD.md §3.2):
column WFO is 1 for a phase whose wall pairs keep first-order states although
``wall_muscl`` gives the other phases MUSCL states there, else 0.
"""
from __future__ import annotations

import numpy as np
from numba import njit

# Columns of the phase table (defined in physics/phase_table.py, numpy-free).
from sphimpact.physics.phase_table import (C0, DLIM, GAMMA, KCOEF, MRAT,  # noqa: F401
                                           N_EOS_COLUMNS, PBG, PMIN, PREF, RHO0, WAPP,
                                           WFO)


@njit(cache=True)
def eos_pressure(rho, rho0, c0, gamma, pref):
    k = rho0 * c0 * c0 / gamma
    return pref + k * ((rho / rho0) ** gamma - 1.0)


@njit(cache=True)
def eos_density(p, rho0, c0, gamma, pref):
    """Inverse of eos_pressure; p below the cavitation limit p_ref - K gives 0."""
    k = rho0 * c0 * c0 / gamma
    a = (p - pref) / k + 1.0
    if a <= 0.0:
        return 0.0
    return rho0 * a ** (1.0 / gamma)


@njit(cache=True)
def eos_sound_speed(rho, rho0, c0, gamma):
    return c0 * (rho / rho0) ** (0.5 * (gamma - 1.0))


#: eos_density_sound_near: the binomial series of (1 + delta)^(1/gamma) to
#: delta^(SERIES_TERMS - 1), used for |delta| < SERIES_DELTA. The first term
#: left out, C(1/gamma, 7) delta^7, is below 2.2e-19 there for every gamma >= 1
#: (|C(alpha, 7)| <= 1/7 for 0 < alpha <= 1, and 2^-56 / 7): under the
#: rounding of the power it replaces (2^-53 = 1.1e-16 relative).
SERIES_TERMS = 7
SERIES_DELTA = 1.0 / 256.0


@njit(cache=True)
def density_sound_constants(eos):
    """Per phase of the table, the constants of eos_density_sound computed as in
    eos_density: (K = rho0 c0^2 / gamma, 1 / gamma), and those of
    eos_density_sound_near: the binomial coefficients C(alpha, q), q <
    SERIES_TERMS, of alpha = 1/gamma (bs[phase, 0]) and of alpha = (gamma -
    1)/(2 gamma) (bs[phase, 1])."""
    n = eos.shape[0]
    kk = np.empty(n)
    ig = np.empty(n)
    bs = np.empty((n, 2, SERIES_TERMS))
    for q in range(n):
        kk[q] = eos[q, RHO0] * eos[q, C0] * eos[q, C0] / eos[q, GAMMA]
        ig[q] = 1.0 / eos[q, GAMMA]
        for v in range(2):
            alpha = ig[q] if v == 0 else 0.5 * (eos[q, GAMMA] - 1.0) / eos[q, GAMMA]
            b = 1.0
            for t in range(SERIES_TERMS):
                bs[q, v, t] = b
                b *= (alpha - t) / (t + 1.0)
    return kk, ig, bs


@njit(cache=True, error_model="numpy")
def eos_density_sound(p, rho0, c0, k, inv_gamma, pref):
    """(rho(p), c(rho(p))) with one power, given K = rho0 c0^2/gamma and
    1/gamma computed as in eos_density: with a = (p - p_ref)/K + 1 =
    (rho/rho0)^gamma, rho = rho0 a^(1/gamma) (eos_density, bitwise) and
    c = c0 (rho/rho0)^((gamma-1)/2) = c0 sqrt(a / a^(1/gamma)) (equal to
    eos_sound_speed to round-off). Below the cavitation limit: (0, 0)."""
    a = (p - pref) / k + 1.0
    # written without a branch (selects), so that the callers' loops stay
    # branch-free; a NaN pressure gives NaN
    am = 0.0 if a <= 0.0 else a
    t = am ** inv_gamma
    c = c0 * np.sqrt(am / t) if not t <= 0.0 else 0.0
    return rho0 * t, c


@njit(cache=True, error_model="numpy")
def eos_density_sound_near(p, p_i, rho_i, c_i, ika, pmin, rho0, c0, k, inv_gamma, pref, bs,
                           ph):
    """eos_density_sound(p, ...) for a pressure p near the pressure p_i of a
    particle of density rho_i and sound speed c_i (a MUSCL state at a pair's
    midpoint), without the power, the division and the root: with a = (p -
    p_ref)/K + 1 = (rho/rho0)^gamma and a_i the same of p_i, a / a_i = 1 + delta,
    delta = (p - p_i) / (K a_i) (ika: 1 / (K a_i) = 1 / (p_i - p_ref + K), from
    the caller, who can share one division between a pair's two sides), so

        rho = rho_i (1 + delta)^(1/gamma),   c = c_i (1 + delta)^((gamma-1)/(2 gamma)),

    each power its binomial series (bs: density_sound_constants), equal to
    eos_density_sound to round-off for |delta| < SERIES_DELTA (see there; delta
    ~ 3e-4 across an impact's steepest liquid pair). Elsewhere, and where p_i
    sits on the cavitation floor pmin (there rho_i is not rho(p_i)),
    eos_density_sound itself."""
    delta = (p - p_i) * ika
    if near_series_valid(delta, ika, p_i, pmin):
        return near_series(delta, rho_i, c_i, bs, ph)
    return eos_density_sound(p, rho0, c0, k, inv_gamma, pref)


@njit(cache=True, inline="always")
def near_series_valid(delta, ika, p_i, pmin):
    """Whether near_series holds for delta = (p - p_i) ika (eos_density_sound_near:
    within the series' range, and p_i not on the cavitation floor)."""
    return abs(delta) < SERIES_DELTA and ika > 0.0 and p_i > pmin


@njit(cache=True, inline="always")
def near_series(delta, rho_i, c_i, bs, ph):
    """(rho_i (1 + delta)^(1/gamma), c_i (1 + delta)^((gamma-1)/(2 gamma))) from
    the binomial series of phase ph (eos_density_sound_near; branch-free, so
    that the flux loop's vector path, fluxes._vector_block, shares it)."""
    sr = bs[ph, 0, SERIES_TERMS - 1]
    sc = bs[ph, 1, SERIES_TERMS - 1]
    for q in range(SERIES_TERMS - 2, -1, -1):
        sr = sr * delta + bs[ph, 0, q]
        sc = sc * delta + bs[ph, 1, q]
    return rho_i * sr, c_i * sc


@njit(cache=True)
def eos_internal_energy(rho, rho0, c0, gamma, pref):
    """Barotropic specific internal energy e(rho) = int_{rho0}^{rho} p/r^2 dr (J/kg),
    zero at rest density; m e is the elastic energy stored in a particle."""
    k = rho0 * c0 * c0 / gamma
    return (pref - k) * (1.0 / rho0 - 1.0 / rho) + k / (rho0 ** gamma * (gamma - 1.0)) * (
        rho ** (gamma - 1.0) - rho0 ** (gamma - 1.0))


@njit(cache=True)
def internal_energy_table(eos):
    """Per phase, the constants of eos_internal_energy computed as there:
    (p_ref - K, 1/rho0, K/(rho0^gamma (gamma - 1)), rho0^(gamma - 1), gamma - 1),
    so that e(rho) = t0 (t1 - 1/rho) + t2 (rho^t4 - t3) costs one power; then
    the cavitation floor's (rho_cav, e(rho_cav), p_cav): below rho_cav = rho(p_cav)
    the pressure is p_cav, so e(rho) = e(rho_cav) + p_cav (1/rho_cav - 1/rho)
    (see cavitating_internal_energy; rho_cav = 0 without a floor)."""
    out = np.empty((eos.shape[0], 8))
    for q in range(eos.shape[0]):
        rho0 = eos[q, RHO0]
        c0 = eos[q, C0]
        gamma = eos[q, GAMMA]
        k = rho0 * c0 * c0 / gamma
        out[q, 0] = eos[q, PREF] - k
        out[q, 1] = 1.0 / rho0
        out[q, 2] = k / (rho0 ** gamma * (gamma - 1.0))
        out[q, 3] = rho0 ** (gamma - 1.0)
        out[q, 4] = gamma - 1.0
        pc = eos[q, PMIN]
        rc = eos_density(pc, rho0, c0, gamma, eos[q, PREF]) if np.isfinite(pc) else 0.0
        out[q, 5] = rc
        out[q, 6] = eos_internal_energy(rc, rho0, c0, gamma, eos[q, PREF]) if rc > 0.0 else 0.0
        out[q, 7] = pc if rc > 0.0 else 0.0
    return out


@njit(cache=True, inline="always")
def table_internal_energy(et, ph, r):
    """e(rho) of phase ph from its row of internal_energy_table, floor included."""
    if r < et[ph, 5]:
        return et[ph, 6] + et[ph, 7] * (1.0 / et[ph, 5] - 1.0 / r)
    return et[ph, 0] * (et[ph, 1] - 1.0 / r) + et[ph, 2] * (r ** et[ph, 4] - et[ph, 3])


def cavitating_internal_energy(rho, rho0, c0, gamma, pref, pcav):
    """Reference (plain Python) e(rho) = int_{rho0}^{rho} max(p(r), p_cav)/r^2 dr."""
    rc = float(eos_density(pcav, rho0, c0, gamma, pref))
    if rho >= rc:
        return float(eos_internal_energy(rho, rho0, c0, gamma, pref))
    return float(eos_internal_energy(rc, rho0, c0, gamma, pref)) + pcav * (1.0 / rc - 1.0 / rho)


def phase_table(phases: list[dict], wall_approach: bool = False) -> np.ndarray:
    """Build the (n_phase, N_EOS_COLUMNS) table from resolved phase dicts
    (keys rho0, c0, gamma and p_ref; p_ref = K for a perfect gas; optional
    p_cavitation, else -inf; optional dissipation_limiter, else 0; the
    background pressure PBG 0: set by a builder with refinement zones;
    optional max_mass_ratio, else inf); WAPP 1 for every phase with
    ``wall_approach`` (numerics.wall_approach_upwind), else 0; WFO 1 for a
    phase with wall_muscl = false (its wall pairs first order), else 0."""
    table = np.zeros((len(phases), N_EOS_COLUMNS))
    for k, ph in enumerate(phases):
        kcoef = ph["rho0"] * ph["c0"] ** 2 / ph["gamma"]
        table[k] = (ph["rho0"], ph["c0"], ph["gamma"], ph["p_ref"], kcoef,
                    ph.get("p_cavitation", -np.inf), ph.get("dissipation_limiter", 0.0), 0.0,
                    ph.get("max_mass_ratio", np.inf), 1.0 if wall_approach else 0.0,
                    0.0 if ph.get("wall_muscl", True) else 1.0)
    return table
