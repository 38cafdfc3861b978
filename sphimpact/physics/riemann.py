"""Riemann solvers for the barotropic two-phase SPH-ALE scheme.

The SPH-ALE fluxes (docs/METHOD.md §2.2-2.3, Vila 1999) need, for every particle pair
(i, j), the solution of the 1D Riemann problem along n_ij between the state of
i (left) and the state of j (right), sampled at the interface speed
s = v0_ij . n_ij. Velocities here are the normal components u = u . n_ij.

Equation of state (docs/METHOD.md §1), absolute pressure, one set of constants
(rho0, c0, gamma, pref) per phase:

    K = rho0 c0^2 / gamma
    p(rho)   = pref + K [(rho/rho0)^gamma - 1]
    c(rho)   = c0 (rho/rho0)^((gamma-1)/2)
    rho(p)   = rho0 ((p - pref)/K + 1)^(1/gamma)
    pmin     = pref - K            (pressure reached as rho -> 0)

A perfect gas has pref = K (p = p0 (rho/rho0)^gamma, pmin = 0); a Tait liquid
has gamma = 7 and pref = p0 of the gas (pmin very negative). gamma > 1.

Two solvers (docs/METHOD.md §2.3):

* ``acoustic_star`` / ``acoustic_sample``: linearised (acoustic) solver with
  impedance Z = rho c on each side; the cheap default of the engine.
  ``acoustic_star_lim`` / ``acoustic_sample_lim``: the same with the
  dissipation limiter of Zhang, Hu & Adams 2017 (J. Comput. Phys. 335): the
  upwind pressure term Z_L Z_R (u_L - u_R)/(Z_L + Z_R) is scaled by
  beta/c_m, beta = min(eta max(u_L - u_R, 0), c_m), c_m = (c_L + c_R)/2:
  none where the pair separates, and in compression the full term only for
  |u_L - u_R| >= c_m/eta (shocks); eta <= 0 is the plain acoustic solver,
  bit for bit.
* ``exact_star`` / ``exact_sample``: exact solution of the isentropic
  (barotropic) Riemann problem, Toro, "Riemann Solvers and Numerical Methods
  for Fluid Dynamics", 3rd ed., ch. 4, adapted to the barotropic EOS: there is
  no energy equation, so a shock obeys the Rankine-Hugoniot conditions of mass
  and momentum only, and a rarefaction keeps the Riemann invariant
  u +- 2c/(gamma-1). Each side has its own EOS, so the same routine solves the
  two-phase (liquid/gas) interface problem of Leduc et al. 2009 (the contact
  u* is the interface velocity, p* is continuous across it).

Wave curves (Toro eqs. 4.5-4.9 with the barotropic wave relations), side K:

    shock       (p > p_K):  f_K(p) = sqrt((p - p_K)(rho*_K - rho_K)/(rho*_K rho_K))
    rarefaction (p <= p_K): f_K(p) = 2/(gamma_K - 1) (c(rho*_K) - c_K)  (<= 0)

with rho*_K = rho_K(p) from side K's EOS. p* is the root of

    G(p) = f_L(p) + f_R(p) + (u_R - u_L) = 0,   p in (max(pmin_L, pmin_R), inf)

and u* = (u_L + u_R)/2 + (f_R(p*) - f_L(p*))/2 (Toro eq. 4.9). Note the sign
convention: f_K is negative on the rarefaction branch (Toro's convention), which
is what makes G increasing and the u* formula consistent with the invariant
u_L + 2c_L/(gamma-1) = u* + 2c*_L/(gamma-1).

Vacuum / cavitation: if G(plow) >= 0 with plow = max(pmin_L, pmin_R), no root
exists: the fluid on the side(s) whose pmin is plow expands to zero density
(for two ideal gases this is Toro's vacuum generation condition
u_R - u_L >= 2c_L/(g_L-1) + 2c_R/(g_R-1)). ``exact_star`` then returns
p* = plow, u* = midpoint of the two vacuum fronts u_L - f_L(plow) and
u_R + f_R(plow), and rho*_K = rho_K(plow) (0 on the cavitating side; a liquid
facing a cavitating gas keeps its density at p = plow). ``exact_sample``
returns rho = 0, p = plow, u = s inside the void. Nothing is NaN.

All solver functions are ``numba.njit(cache=True)`` scalar functions (float64
in, tuple of float64 out, no allocation) meant to be called from the engine's
numba kernels. ``riemann_profile`` and ``state_from_pressure`` are plain
Python helpers for tests and reports.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "eos_pressure",
    "eos_density",
    "eos_sound_speed",
    "acoustic_star",
    "acoustic_sample",
    "acoustic_star_lim",
    "acoustic_sample_lim",
    "exact_star",
    "exact_sample",
    "riemann_profile",
    "state_from_pressure",
]

_RTOL = 1e-12   # relative tolerance on p* (Newton step size)
_MAXIT = 60     # Newton/bisection iterations


# Equation of state (docs/METHOD.md §1): one definition, in eos.py.
from sphimpact.physics.eos import eos_density, eos_pressure, eos_sound_speed  # noqa: E402


# ---------------------------------------------------------------------------
# Linearised acoustic solver (docs/METHOD.md §2.3)
# ---------------------------------------------------------------------------

@njit(cache=True)
def acoustic_star(rhoL, uL, pL, cL, rhoR, uR, pR, cR):
    """Linearised (acoustic) Riemann solver, Z = rho c per side: see
    acoustic_star_lim (this is it without the limiter)."""
    return acoustic_star_lim(rhoL, uL, pL, cL, rhoR, uR, pR, cR, 0.0)


@njit(cache=True)
def acoustic_star_lim(rhoL, uL, pL, cL, rhoR, uR, pR, cR, eta):
    """Linearised (acoustic) Riemann solver, Z = rho c per side, with the
    dissipation limiter eta (<= 0: none; Zhang, Hu & Adams 2017).

    Returns (pstar, ustar, rhostarL, rhostarR):
        u*     = (ZL uL + ZR uR + pL - pR)/(ZL + ZR)
        p*     = (ZR pL + ZL pR + ZL ZR (uL - uR) f)/(ZL + ZR)
        rho*_K = rho_K + (p* - p_K)/c_K^2
    with f = 1 (eta <= 0): the intersection of the linear characteristic
    relations p* - pL = -ZL (u* - uL) and p* - pR = ZR (u* - uR); with the
    limiter f = min(eta max(uL - uR, 0), c_m)/c_m in [0, 1]. The densities are
    not clipped (a strong rarefaction can make them negative).
    """
    pstar, ustar = acoustic_contact(rhoL, uL, pL, cL, rhoR, uR, pR, cR, eta)
    rhostarL = rhoL + (pstar - pL) / (cL * cL)
    rhostarR = rhoR + (pstar - pR) / (cR * cR)
    return pstar, ustar, rhostarL, rhostarR


@njit(cache=True, inline="always")
def acoustic_contact(rhoL, uL, pL, cL, rhoR, uR, pR, cR, eta):
    """(p*, u*) of acoustic_star_lim (one division: 1/(ZL + ZR))."""
    zL = rhoL * cL
    zR = rhoR * cR
    izs = 1.0 / (zL + zR)
    du = uL - uR
    if eta > 0.0:
        cm = 0.5 * (cL + cR)
        du *= min(eta * max(du, 0.0), cm) / cm
    ustar = (zL * uL + zR * uR + pL - pR) * izs
    pstar = (zR * pL + zL * pR + zL * zR * du) * izs
    return pstar, ustar


@njit(cache=True)
def acoustic_sample(s, rhoL, uL, pL, cL, rhoR, uR, pR, cR):
    """acoustic_sample_lim without the limiter."""
    return acoustic_sample_lim(s, rhoL, uL, pL, cL, rhoR, uR, pR, cR, 0.0)


@njit(cache=True)
def acoustic_sample_lim(s, rhoL, uL, pL, cL, rhoR, uR, pR, cR, eta):
    """State (rho, u, p, side) of the acoustic solution (limiter eta,
    acoustic_star_lim) on the ray x/t = s.

    Waves: left at uL - cL, contact at u*, right at uR + cR.
    side = -1.0 if s <= u* (left of the contact) else +1.0; the engine uses it
    to upwind the tangential velocity.
    """
    pstar, ustar = acoustic_contact(rhoL, uL, pL, cL, rhoR, uR, pR, cR, eta)
    side = -1.0 if s <= ustar else 1.0
    if s <= uL - cL:
        return rhoL, uL, pL, side
    if s >= uR + cR:
        return rhoR, uR, pR, side
    # the star density of the sampled side only (acoustic_star_lim's rho*_K)
    if s <= ustar:
        return rhoL + (pstar - pL) / (cL * cL), ustar, pstar, side
    return rhoR + (pstar - pR) / (cR * cR), ustar, pstar, side


# ---------------------------------------------------------------------------
# Exact barotropic solver (Toro ch. 4 adapted; Leduc et al. 2009)
# ---------------------------------------------------------------------------

@njit(cache=True)
def _wave_curve(p, rhoK, pK, cK, gamma, pminK):
    """Wave curve of side K at pressure p: (f_K, df_K/dp, rho*_K, c*_K).

    Written in x = (p - pmin_K)/q with q = rho_K c_K^2/gamma = K (rho_K/rho0)^gamma
    = p_K - pmin_K, so that rho*_K/rho_K = x^(1/gamma) exactly. Weak waves use
    log1p((p - p_K)/q) (no cancellation); strong rarefactions use
    log((p - pmin_K)/q), which keeps p resolved down to the vacuum
    (p - p_K would lose p below one ulp of p_K).
    """
    q = rhoK * cK * cK / gamma
    x = (p - pminK) / q
    if x <= 0.0:
        # p at (or below) pmin_K: full expansion to zero density, f = -2c/(g-1)
        return -2.0 * cK / (gamma - 1.0), math.inf, 0.0, 0.0
    d = (p - pK) / q
    lg = math.log1p(d) if d > -0.5 else math.log(x)                    # = gamma ln(rho*/rhoK)
    rstar = rhoK * math.exp(lg / gamma)                                # rho(p)
    cstar = cK * math.exp(lg * (gamma - 1.0) / (2.0 * gamma))          # c(rho(p))
    zstar = rstar * cstar
    if p > pK:
        # shock: mass + momentum Rankine-Hugoniot, f^2 = (p - pK)(1/rhoK - 1/rho*)
        a = p - pK
        e = math.expm1(lg / gamma)                   # rho*/rhoK - 1 > 0
        b = e / (rhoK * (1.0 + e))                   # 1/rhoK - 1/rho*
        f = math.sqrt(a * b)
        if f > 0.0:
            df = (b + a / (zstar * zstar)) / (2.0 * f)   # d(1/rho*)/dp = 1/(rho* c*)^2
        else:
            df = 1.0 / (rhoK * cK)                   # acoustic limit
    else:
        # rarefaction: invariant u +- 2c/(g-1), f = 2/(g-1)(c* - cK) <= 0
        f = 2.0 * cK / (gamma - 1.0) * math.expm1(lg * (gamma - 1.0) / (2.0 * gamma))
        df = 1.0 / zstar                             # df/dp = 1/(rho* c*)
    return f, df, rstar, cstar


@njit(cache=True)
def _shock_mass_flux(p, rhoK, pK, cK, gamma):
    """Mass flux m = rho_K |u_K - S| through a shock of side K (p > p_K).

    From mass + momentum RH: m^2 = (p - pK)/(1/rhoK - 1/rho*); the same speed
    as S = (rho* u* - rhoK uK)/(rho* - rhoK), without its cancellation for
    weak shocks. Acoustic limit rho_K c_K.
    """
    q = rhoK * cK * cK / gamma
    a = p - pK
    e = math.expm1(math.log1p(a / q) / gamma)
    b = e / (rhoK * (1.0 + e))
    if a > 0.0 and b > 0.0:
        return math.sqrt(a / b)
    return rhoK * cK


@njit(cache=True)
def _exact_star_full(rhoL, uL, rhoR, uR, rho0L, c0L, gL, prefL, rho0R, c0R, gR, prefR):
    """Exact star state with everything the sampler needs.

    Returns (pstar, ustar, uLstar, uRstar, rstarL, rstarR, cstarL, cstarR,
    pL, cL, pR, cR, plow). uLstar/uRstar are the velocities at which the left
    and right star regions end; they equal ustar unless a void opened.
    """
    pL = eos_pressure(rhoL, rho0L, c0L, gL, prefL)
    pR = eos_pressure(rhoR, rho0R, c0R, gR, prefR)
    cL = eos_sound_speed(rhoL, rho0L, c0L, gL)
    cR = eos_sound_speed(rhoR, rho0R, c0R, gR)
    pminL = prefL - rho0L * c0L * c0L / gL
    pminR = prefR - rho0R * c0R * c0R / gR
    plow = max(pminL, pminR)
    du = uR - uL

    # vacuum / cavitation: G(plow) >= 0 means no root above plow
    fL, dfL, rL, csL = _wave_curve(plow, rhoL, pL, cL, gL, pminL)
    fR, dfR, rR, csR = _wave_curve(plow, rhoR, pR, cR, gR, pminR)
    if fL + fR + du >= 0.0:
        uLs = uL - fL                      # left vacuum front (u + 2c/(g-1) at c* = 0)
        uRs = uR + fR                      # right vacuum front
        ustar = 0.5 * (uL + uR) + 0.5 * (fR - fL)   # = (uLs + uRs)/2
        return (plow, ustar, uLs, uRs, rL, rR, csL, csR, pL, cL, pR, cR, plow)

    # initial guess: acoustic p*, kept inside the admissible interval
    zL = rhoL * cL
    zR = rhoR * cR
    p = (zR * pL + zL * pR + zL * zR * (uL - uR)) / (zL + zR)
    if not (p > plow):
        p = plow + 0.5 * (min(pL, pR) - plow)

    # Safeguarded Newton on G (increasing in p), with the step taken in
    # y = ln(p - plow): iterates stay above plow by construction, G(y) is
    # convex on both branches (power laws of p - pmin_K), so Newton approaches
    # the root monotonically from above and needs O(1) steps per decade towards
    # the vacuum. Bracket [a, b] kept; geometric bisection as fallback.
    a = plow
    b = math.inf
    for _ in range(_MAXIT):
        fL, dfL, rL, csL = _wave_curve(p, rhoL, pL, cL, gL, pminL)
        fR, dfR, rR, csR = _wave_curve(p, rhoR, pR, cR, gR, pminR)
        g = fL + fR + du
        if g == 0.0:
            break
        if g < 0.0:
            a = p
        else:
            b = p
        dy = -g / ((dfL + dfR) * (p - plow))
        if dy > 40.0:                              # cap the step (NaN falls through)
            dy = 40.0
        elif dy < -40.0:
            dy = -40.0
        pn = plow + (p - plow) * math.exp(dy)
        if abs(pn - p) <= _RTOL * abs(p) + 4e-16 * (p - plow):
            if pn > a and pn < b:
                p = pn
            break
        if not (pn > a and pn < b):
            if b == math.inf:
                pn = plow + 10.0 * (p - plow)
            elif a > plow:
                pn = plow + math.sqrt((a - plow) * (b - plow))
            else:
                pn = plow + 0.5 * (b - plow)
        p = pn
    fL, dfL, rL, csL = _wave_curve(p, rhoL, pL, cL, gL, pminL)
    fR, dfR, rR, csR = _wave_curve(p, rhoR, pR, cR, gR, pminR)
    ustar = 0.5 * (uL + uR) + 0.5 * (fR - fL)      # Toro eq. 4.9
    return (p, ustar, ustar, ustar, rL, rR, csL, csR, pL, cL, pR, cR, plow)


@njit(cache=True)
def exact_star(rhoL, uL, rhoR, uR, rho0L, c0L, gL, prefL, rho0R, c0R, gR, prefR):
    """Exact barotropic Riemann solver, each side with its own EOS.

    Inputs: densities and normal velocities of the left (i) and right (j)
    states and the EOS constants (rho0, c0, gamma, pref) of each side.
    Returns (pstar, ustar, rhostarL, rhostarR). In the vacuum/cavitation case
    p* = max(pminL, pminR), u* = midpoint of the vacuum fronts, densities
    rho_K(p*) (0 on the side that cavitates); see the module docstring.
    """
    r = _exact_star_full(rhoL, uL, rhoR, uR, rho0L, c0L, gL, prefL,
                         rho0R, c0R, gR, prefR)
    return r[0], r[1], r[4], r[5]


@njit(cache=True)
def exact_sample(s, rhoL, uL, rhoR, uR, rho0L, c0L, gL, prefL, rho0R, c0R, gR, prefR):
    """Exact self-similar solution sampled on the ray x/t = s: (rho, u, p, side).

    Left wave: shock of speed S_L = u_L - m_L/rho_L (mass RH) if p* > p_L, else
    a rarefaction fan from u_L - c_L (head) to u* - c*_L (tail) with
    c = 2/(g+1)(c_L + (g-1)/2 (u_L - s)), u = s + c. Contact at u*. Right wave
    mirrored (S_R = u_R + m_R/rho_R; fan c = 2/(g+1)(c_R - (g-1)/2 (u_R - s)),
    u = s - c). side = -1.0 if s <= u* else +1.0. Vacuum case: the star
    regions end at the vacuum fronts and the void between returns
    (0, s, max(pminL, pminR)).
    """
    (pstar, ustar, uLs, uRs, rstarL, rstarR, cstarL, cstarR,
     pL, cL, pR, cR, plow) = _exact_star_full(rhoL, uL, rhoR, uR, rho0L, c0L, gL,
                                              prefL, rho0R, c0R, gR, prefR)
    side = -1.0 if s <= ustar else 1.0
    if s <= uLs:
        # left of the (left) contact
        if pstar > pL:
            sL = uL - _shock_mass_flux(pstar, rhoL, pL, cL, gL) / rhoL
            if s <= sL:
                return rhoL, uL, pL, side
            return rstarL, uLs, pstar, side
        if s <= uL - cL:
            return rhoL, uL, pL, side
        if s >= uLs - cstarL:
            return rstarL, uLs, pstar, side
        c = max(2.0 / (gL + 1.0) * (cL + 0.5 * (gL - 1.0) * (uL - s)), 0.0)
        rho = rho0L * (c / c0L) ** (2.0 / (gL - 1.0))
        return rho, s + c, eos_pressure(rho, rho0L, c0L, gL, prefL), side
    if s >= uRs:
        # right of the (right) contact
        if pstar > pR:
            sR = uR + _shock_mass_flux(pstar, rhoR, pR, cR, gR) / rhoR
            if s >= sR:
                return rhoR, uR, pR, side
            return rstarR, uRs, pstar, side
        if s >= uR + cR:
            return rhoR, uR, pR, side
        if s <= uRs + cstarR:
            return rstarR, uRs, pstar, side
        c = max(2.0 / (gR + 1.0) * (cR - 0.5 * (gR - 1.0) * (uR - s)), 0.0)
        rho = rho0R * (c / c0R) ** (2.0 / (gR - 1.0))
        return rho, s - c, eos_pressure(rho, rho0R, c0R, gR, prefR), side
    # between the two vacuum fronts (only when a void opened)
    return 0.0, s, plow, side


# ---------------------------------------------------------------------------
# Plain-Python helpers (tests, reports)
# ---------------------------------------------------------------------------

_EOS_KEYS = ("rho0", "c0", "gamma", "pref")


def state_from_pressure(p, rho0, c0, gamma, pref, u=0.0):
    """State dict for :func:`riemann_profile` from an absolute pressure.

    Returns {rho0, c0, gamma, pref, rho, u, p, c} with rho = rho(p) and
    c = c(rho) from the EOS.
    """
    rho = float(eos_density(float(p), float(rho0), float(c0), float(gamma), float(pref)))
    return {
        "rho0": float(rho0), "c0": float(c0), "gamma": float(gamma), "pref": float(pref),
        "rho": rho, "u": float(u), "p": float(p),
        "c": float(eos_sound_speed(rho, float(rho0), float(c0), float(gamma))),
    }


def riemann_profile(x, t, x0, left, right):
    """Exact solution of the Riemann problem with discontinuity at x0.

    left/right: dicts with keys rho0, c0, gamma, pref, rho, u (extra keys are
    ignored). Returns {"rho", "u", "p"}: numpy arrays shaped like x, at time
    t >= 0 (at t = 0 the initial data, x = x0 taken as right state).
    """
    x = np.asarray(x, dtype=np.float64)
    t = float(t)
    if t < 0.0:
        raise ValueError(f"riemann_profile: t must be >= 0, got {t}")
    argsL = (float(left["rho"]), float(left["u"]))
    argsR = (float(right["rho"]), float(right["u"]))
    eosL = tuple(float(left[k]) for k in _EOS_KEYS)
    eosR = tuple(float(right[k]) for k in _EOS_KEYS)
    rho = np.empty_like(x)
    u = np.empty_like(x)
    p = np.empty_like(x)
    for idx, xi in np.ndenumerate(x):
        if t > 0.0:
            s = (xi - x0) / t
        else:
            s = -math.inf if xi < x0 else math.inf
        r, v, pp, _ = exact_sample(s, argsL[0], argsL[1], argsR[0], argsR[1], *eosL, *eosR)
        rho[idx] = r
        u[idx] = v
        p[idx] = pp
    return {"rho": rho, "u": u, "p": p}
