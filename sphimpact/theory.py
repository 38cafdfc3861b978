"""Reference theory for the liquid-impact benchmarks: pure numpy/scipy functions.

What is here (docs/METHOD.md §4-5):

* perfect-gas ullage pressure ``p0 = rho0 c0^2 / gamma`` and the impact number
  ``S = rho_l g h / p0`` (docs/METHOD.md §4);
* Froude scaling of a case description (partial, PFS, and complete, CFS) and
  the conversion of model-scale results back to full scale (section 3;
  Guilcher et al., ISOPE 2010, Table 1 notes);
* the semi-analytic 1D piston model of section 4 (Bagnold 1939; Dias, Ghidaglia
  & Le Coq 2008): an incompressible liquid piston of height L falling onto an
  isentropic, massless gas column of height H1 with a closed bottom, under
  either a closed gas column of height H2 (``top="closed"``) or the constant
  pressure p0 (``top="open"``).

Piston model, dimensionless (X = x/H1, tau = t sqrt(g/H1), S = rho_l g L/p0,
r = H2/H1)::

    X'' = [X^(-gamma) - p_top/p0] / S - 1,   X(0) = 1, X'(0) = 0
    p_top/p0 = (r / (r + 1 - X))^gamma  (closed)   or 1 (open)
    p_bottom/p0 = X^(-gamma)

The system is conservative with the first integral (:func:`piston_energy`)::

    E = X'^2/2 + X + [X^(1-gamma)/(gamma-1) + P_top(X)] / S
    P_top = X (open)   or   r^gamma (r + 1 - X)^(1-gamma)/(gamma-1) (closed)

so the motion is periodic; it starts at a turning point (X = 1, X' = 0), hence
the first pressure peak (the other turning point, X = X_m) is reached after
exactly half a period. Over whole periods the time mean of X'' vanishes, so
the time mean of p_bottom/p0 - p_top/p0 is exactly S (for the open top: the
mean bottom pressure is the equilibrium pressure (1 + S) p0).

Measured against the numbers printed in docs/METHOD.md §5 (gamma = 1.16):

* open top, S = 1.01: (p_max - p0)/p0 = 3.64917, first peak at tau = 1.56972
  (doc: 3.649, 1.570);
* closed tube 2 m / 8 m / 5 m (r = 2.5), S = 1.01: (p_max - p0)/p0 = 2.93440,
  first peak at t = 0.71484 s (doc: 2.934, 0.715 s). These digits need S = 1.01
  itself (L = 1.01 p0/(rho_l g) = 7.988 m for p0 = 300^2/1.16 Pa, rho_l = 1000):
  with L = 8 m (S = 1.0115) the peak is 2.9416, with L = 7.99 m
  (S = 1.01026) it is 2.9356 (open top: 3.6578 and 3.6506);
* small S: (p_max - p0)/p0 = 2S (1 + 0.62 S + ...) for the open top; for the
  closed tube the linear limit is 2S r/(1 + r) (the upper gas column stiffens
  the spring), see :func:`peak_asymptote_small`;
* large S: [1 + (gamma-1)(1+S)]^(gamma/(gamma-1)) is a strict upper bound of
  the *absolute* open-top peak p_max/p0, approached as S -> infinity
  (ratio 0.614 at S = 1, 0.992 at S = 10, 1 - 1.3e-7 at S = 100), see
  :func:`peak_asymptote_large`.

References: Bagnold, R. A. (1939), Interim report on wave-pressure research,
J. Inst. Civil Eng. 12; Dias, F., Ghidaglia, J.-M. & Le Coq, G. (2008), On the
fluid dynamics models for sloshing, ISOPE; Guilcher, P.-M., Oger, G., Brosset,
L., Jacquin, E., Grenier, N. & Le Touze, D. (2010), Simulation of liquid
impacts with a two-phase parallel SPH model, ISOPE.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from sphimpact.errors import InputError

SCALING_LAWS = ("pfs", "cfs")
TOPS = ("closed", "open")

# solve_ivp settings of the piston ODE (docs/METHOD.md §5 reference).
_METHOD = "DOP853"
_RTOL = 1e-10
_ATOL = 1e-12


# --------------------------------------------------------------------------
# argument checks (InputError is a ValueError naming the argument)


def _positive(name: str, value) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise InputError(name, f"must be a finite number > 0, got {value!r}")
    return value


def _gamma(value) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 1.0):
        raise InputError("gamma", f"must be a finite number > 1, got {value!r}")
    return value


def _ratio_r(r):
    return None if r is None else _positive("r", r)


def _top(top: str) -> str:
    if top not in TOPS:
        raise InputError("top", f"must be one of {TOPS}, got {top!r}")
    return top


# --------------------------------------------------------------------------
# section 3: p0, impact number, Froude scaling


def perfect_gas_p0(rho0: float, c0: float, gamma: float) -> float:
    """Ullage pressure of the isentropic perfect gas, p0 = rho0 c0^2 / gamma (Pa)."""
    rho0 = _positive("rho0", rho0)
    c0 = _positive("c0", c0)
    gamma = _positive("gamma", gamma)
    return rho0 * c0 * c0 / gamma


def impact_number(rho_l: float, g: float, h: float, p0: float) -> float:
    """Impact number S = rho_l g h / p0 (h: height of the liquid column)."""
    rho_l = _positive("rho_l", rho_l)
    g = _positive("g", g)
    h = _positive("h", h)
    p0 = _positive("p0", p0)
    return rho_l * g * h / p0


def _scale_ratio(ratio) -> float:
    return _positive("ratio", ratio)


def froude_factors(ratio: float, law: str) -> dict:
    """Multipliers taking a full-scale case to model scale 1/``ratio``
    (docs/METHOD.md §4), per kind of quantity: lengths /λ, times and velocities
    /√λ under both laws (g kept); sound speeds /√λ and pressures /λ under
    complete Froude scaling only (same fluids under partial scaling)."""
    ratio = _scale_ratio(ratio)
    if law not in SCALING_LAWS:
        raise InputError("law", f"must be one of {SCALING_LAWS}, got {law!r}")
    root = math.sqrt(ratio)
    cfs = law == "cfs"
    return {"length": 1.0 / ratio, "time": 1.0 / root, "velocity": 1.0 / root,
            "sound_speed": 1.0 / root if cfs else 1.0, "pressure": 1.0 / ratio if cfs else 1.0,
            "density": 1.0}


def froude_scale_case(case: dict, ratio: float, law: str) -> dict:
    """Froude-scale a flat case description to model scale 1/``ratio``.

    ``case`` holds ``rho_gas, rho_liquid, c_gas, c_liquid, gamma_gas,
    gamma_liquid``, ``lengths`` (name -> metres, e.g. gas_below, liquid,
    gas_above, dx) and optionally ``t_end`` (s). Both laws divide every length
    by ``ratio`` and ``t_end`` by sqrt(ratio) and keep g:

    * ``"pfs"`` (partial): same fluids (same rho, c, gamma, hence same p0), so
      the impact number becomes S/ratio;
    * ``"cfs"`` (complete): sound speeds of both phases / sqrt(ratio), same
      densities and gammas, so p0 = rho c^2/gamma is / ratio and S is kept.

    Returns a new dict (the input is not modified); other keys are copied
    unchanged. ``scale`` is set to ``case.get("scale", 1) / ratio`` (1/ratio
    for a full-scale input) and ``scaling_law`` to ``law``.
    """
    f = froude_factors(ratio, law)
    ratio = _scale_ratio(ratio)
    if not isinstance(case.get("lengths"), dict):
        raise InputError("case.lengths", "must be a dict of name -> length in metres")
    out = copy.deepcopy(case)
    out["lengths"] = {k: float(v) * f["length"] for k, v in case["lengths"].items()}
    if case.get("t_end") is not None:
        out["t_end"] = float(case["t_end"]) * f["time"]
    if law == "cfs":
        for key in ("c_gas", "c_liquid"):
            if key not in case:
                raise InputError(f"case.{key}", "is required for complete Froude scaling")
            out[key] = float(case[key]) * f["sound_speed"]
    out["scale"] = float(case.get("scale", 1.0)) / ratio
    out["scaling_law"] = law
    return out


def to_full_scale_time(t_ms, ratio: float):
    """Model-scale time(s) back to full scale: t_fs = t_ms sqrt(ratio)."""
    return np.asarray(t_ms, dtype=float) * math.sqrt(_scale_ratio(ratio))


def to_full_scale_pressure(p_ms, ratio: float, rho_l_fs: float, rho_l_ms: float):
    """Model-scale pressure(s) back to full scale: p_ms ratio rho_l_fs/rho_l_ms.

    The function scales whatever it is given. Under CFS p0 itself is
    p0_fs/ratio, so *absolute* pressures scale exactly and are what should be
    passed. Under PFS p0 is the same at both scales: scaling an absolute
    pressure is then meaningless, pass the gauge pressure p - p0 instead
    (the paper normalises every liquid to water: rho_l_fs = 1000).
    """
    ratio = _scale_ratio(ratio)
    rho_l_fs = _positive("rho_l_fs", rho_l_fs)
    rho_l_ms = _positive("rho_l_ms", rho_l_ms)
    return np.asarray(p_ms, dtype=float) * ratio * rho_l_fs / rho_l_ms


# --------------------------------------------------------------------------
# section 4: dimensionless piston model


def piston_rhs(tau, y, S, gamma, r=None):
    """Right-hand side of the piston ODE for y = (X, X'); ``r=None``: open top."""
    X, V = y[0], y[1]
    p_top = 1.0 if r is None else (r / (r + 1.0 - X)) ** gamma
    return np.array([V, (X ** (-gamma) - p_top) / S - 1.0])


def piston_energy(X, V, S, gamma, r=None):
    """First integral of the piston ODE (kinetic + gravity + gas potential).

    Dimensionless (energy / (m g H1)); constant along exact trajectories.
    Works on arrays.
    """
    X = np.asarray(X, dtype=float)
    V = np.asarray(V, dtype=float)
    gas = X ** (1.0 - gamma) / (gamma - 1.0)
    if r is None:
        gas = gas + X
    else:
        gas = gas + r**gamma * (r + 1.0 - X) ** (1.0 - gamma) / (gamma - 1.0)
    return 0.5 * V * V + X + gas / S


def _check_piston(S, gamma, r):
    return _positive("S", S), _gamma(gamma), _ratio_r(r)


def _x_floor(S, gamma):
    """Lower bound of the first minimum X_m (open top; closed top is higher).

    From the open-top energy integral, X_m^(1-gamma) < 1 + (gamma-1)(1+S).
    """
    return (1.0 + (gamma - 1.0) * (1.0 + S)) ** (-1.0 / (gamma - 1.0))


def _solve(S, gamma, r, tau_end, events=None):
    # At large S, X_m -> 0: the absolute tolerance on X is lowered below
    # rtol * X_m so the compressed state keeps its relative accuracy.
    atol = [min(_ATOL, _RTOL * _x_floor(S, gamma)), _ATOL]
    sol = solve_ivp(
        piston_rhs, (0.0, tau_end), [1.0, 0.0], method=_METHOD,
        rtol=_RTOL, atol=atol, dense_output=True, events=events,
        args=(S, gamma, r),
    )
    if sol.status < 0:
        # e.g. S >~ 2000 at gamma = 1.16: the compression lasts less than the
        # float spacing of tau (p_max/p0 > 1e14)
        raise RuntimeError(f"piston ODE failed at tau = {sol.t[-1]:.6g} "
                           f"(S={S}, gamma={gamma}, r={r}): {sol.message}")
    return sol


def piston_linear_period(S: float, gamma: float, r=None) -> float:
    """Small-amplitude (linearised) period in tau: 2 pi sqrt(S / (gamma (1 + 1/r)))."""
    S, gamma, r = _check_piston(S, gamma, r)
    stiffness = gamma * (1.0 if r is None else 1.0 + 1.0 / r)
    return 2.0 * math.pi * math.sqrt(S / stiffness)


def piston_solution(S: float, gamma: float, r=None, tau_end: float = 10.0):
    """Dense solution of the piston ODE on [0, tau_end] (scipy ``OdeResult``).

    ``sol.sol(tau)`` gives the rows (X, X') at any tau in the interval.
    """
    S, gamma, r = _check_piston(S, gamma, r)
    return _solve(S, gamma, r, _positive("tau_end", tau_end))


def piston_trace(S: float, gamma: float, r=None, tau_end: float = 10.0, n: int = 2001):
    """Integrate the piston ODE on [0, tau_end] at ``n`` equally spaced times.

    Returns ``(tau, X, p_bottom_over_p0)`` (absolute pressure ratio X^-gamma).
    """
    if int(n) < 2:
        raise InputError("n", f"must be an integer >= 2, got {n!r}")
    tau = np.linspace(0.0, tau_end, int(n))
    X = piston_solution(S, gamma, r, tau_end).sol(tau)[0]
    return tau, X, X ** (-gamma)


def _peak_event(tau, y, *args):
    return y[1]


_peak_event.terminal = True
_peak_event.direction = 1.0  # X' from negative to positive: first minimum of X


def piston_first_peak(S: float, gamma: float, r=None):
    """First pressure maximum (first minimum of X) of the piston ODE.

    Returns ``(tau_peak, p_peak_over_p0)``, both dimensionless; the pressure
    is the absolute ratio p_bottom/p0 = X_m^-gamma. The period of the
    (undamped, periodic) motion is exactly 2 tau_peak.
    """
    S, gamma, r = _check_piston(S, gamma, r)
    # Half a period is below both the free-fall time sqrt(2) and the linear
    # half period for the stiffening gas spring; the bound is generous.
    tau_max = 10.0 + 4.0 * piston_linear_period(S, gamma, r)
    sol = _solve(S, gamma, r, tau_max, events=_peak_event)
    if len(sol.t_events[0]) == 0:
        raise RuntimeError(f"no pressure peak before tau = {tau_max:g} (S={S}, gamma={gamma}, r={r})")
    tau_peak = float(sol.t_events[0][0])
    X_m = float(sol.y_events[0][0][0])
    return tau_peak, X_m ** (-gamma)


def open_top_first_peak_energy(S: float, gamma: float):
    """Open-top first peak from the energy integral.

    Solves (S + 1)(gamma - 1)(1 - X_m) = X_m^(1-gamma) - 1 for its nontrivial
    root X_m in (0, 1) (brentq on the equation divided by 1 - X_m, which has
    a single root there). Returns ``(X_m, p_max_over_p0)`` with
    p_max/p0 = X_m^-gamma (absolute).
    """
    S = _positive("S", S)
    gamma = _gamma(gamma)

    def f(X):
        if X >= 1.0:  # limit of the secant slope at X = 1
            return S * (gamma - 1.0)
        return (S + 1.0) * (gamma - 1.0) + math.expm1((1.0 - gamma) * math.log(X)) / (X - 1.0)

    X_m = brentq(f, _x_floor(S, gamma), 1.0, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
    return X_m, X_m ** (-gamma)


def peak_asymptote_small(S: float, r=None) -> float:
    """Small-S limit of the gauge peak (p_max - p0)/p0.

    2S for the open top (docs/METHOD.md §5; exact ratio 1 + 0.62 S + ...
    at gamma = 1.16), 2S r/(1 + r) for the closed tube (linear oscillator
    with both gas columns as springs, released from rest at twice the
    equilibrium deflection).
    """
    S = _positive("S", S)
    r = _ratio_r(r)
    return 2.0 * S if r is None else 2.0 * S * r / (1.0 + r)


def peak_asymptote_large(S: float, gamma: float) -> float:
    """Large-S limit of the *absolute* open-top peak p_max/p0.

    [1 + (gamma - 1)(1 + S)]^(gamma/(gamma - 1)): the energy integral with
    the X_m term dropped. A strict upper bound of p_max/p0 for every S,
    approached as S -> infinity.
    """
    S = _positive("S", S)
    gamma = _gamma(gamma)
    return (1.0 + (gamma - 1.0) * (1.0 + S)) ** (gamma / (gamma - 1.0))


# --------------------------------------------------------------------------
# dimensional wrappers


def _dimensionless(H1, L, H2, rho_l, p0, gamma, g, top):
    H1 = _positive("H1", H1)
    S = impact_number(rho_l, g, L, p0)
    r = _positive("H2", H2) / H1 if _top(top) == "closed" else None
    return H1, S, _gamma(gamma), r, math.sqrt(g / H1)


def piston_bottom_pressure(t, H1, L, H2, rho_l, p0, gamma, g=9.81, top="closed"):
    """Absolute bottom pressure (Pa) of the piston model at times ``t`` >= 0 (s).

    ``H2`` is ignored for ``top="open"``. Returns an array of the shape of ``t``.
    """
    H1, S, gamma, r, rate = _dimensionless(H1, L, H2, rho_l, p0, gamma, g, top)
    t = np.asarray(t, dtype=float)
    if t.size and not (np.all(np.isfinite(t)) and t.min() >= 0.0):
        raise InputError("t", "times must be finite and >= 0")
    tau = t * rate
    tau_end = float(tau.max()) if tau.size and tau.max() > 0.0 else 1.0
    X = _solve(S, gamma, r, tau_end).sol(tau.ravel())[0].reshape(tau.shape)
    return p0 * X ** (-gamma)


def piston_peak(H1, L, H2, rho_l, p0, gamma, g=9.81, top="closed"):
    """First bottom-pressure peak of the piston model: ``(t_peak_s, p_peak_Pa)`` (absolute)."""
    H1, S, gamma, r, rate = _dimensionless(H1, L, H2, rho_l, p0, gamma, g, top)
    tau_peak, p_peak = piston_first_peak(S, gamma, r)
    return tau_peak / rate, p0 * p_peak


def moving_wall_piston(t, H1, L, H2, rho_l, p0, gamma, wall, g=9.81, top="closed"):
    """The piston model with a moving bottom wall (docs/METHOD.md §5.3): the
    wall at height s(t) = ``wall(t)`` (m, s(0) = 0) compresses the gas column
    between it and the liquid's bottom X(t) (X(0) = H1)::

        rho_l L X'' = p_b - p_top - rho_l L g,   X(0) = H1, X'(0) = 0
        p_b = p0 (H1 / (X - s))^gamma,   p_top = p0 (H2 / (H1 + H2 - X))^gamma (closed)

    (p_top = p0 for ``top="open"``; isentropic, massless gas, incompressible
    liquid). Returns (X, p_b) at the times ``t`` (s), absolute Pa."""
    H1 = _positive("H1", H1)
    L = _positive("L", L)
    gamma = _gamma(gamma)
    closed = _top(top) == "closed"
    if closed:
        H2 = _positive("H2", H2)
    M = float(rho_l) * L
    t = np.asarray(t, dtype=float)
    if t.size and not (np.all(np.isfinite(t)) and t.min() >= 0.0):
        raise InputError("t", "times must be finite and >= 0")

    def rhs(tt, y):
        pb = p0 * (H1 / (y[0] - wall(tt))) ** gamma
        pt = p0 * (H2 / (H1 + H2 - y[0])) ** gamma if closed else p0
        return [y[1], (pb - pt) / M - g]

    t_end = float(t.max()) if t.size and t.max() > 0.0 else 1.0
    # (max_step: a wall law with corners, e.g. a ramp, is integrated across them)
    sol = solve_ivp(rhs, (0.0, t_end), [H1, 0.0], method=_METHOD, rtol=_RTOL,
                    atol=[_ATOL * H1, _ATOL * H1], dense_output=True, max_step=t_end / 200)
    if sol.status < 0:
        raise RuntimeError(f"moving-wall piston ODE failed at t = {sol.t[-1]:.6g} s: "
                           f"{sol.message}")
    X = sol.sol(t.ravel())[0].reshape(t.shape)
    s_w = np.vectorize(wall, otypes=[float])(t)
    return X, p0 * (H1 / (X - s_w)) ** gamma


@dataclass(frozen=True)
class SpringWallSolution:
    """The spring-wall piston (:func:`spring_wall_piston`) at the times ``t``:
    the liquid's bottom X, the wall's displacement s (positive into the
    fluid) and velocities, the gas pressure on the wall p_b (absolute), and
    the energy budget: E (mechanical + gas) and the energy the damper took,
    D = int c s'^2 dt, so that E + D = E(0)."""

    t: np.ndarray
    X: np.ndarray
    V: np.ndarray
    s: np.ndarray
    w: np.ndarray
    p_b: np.ndarray
    energy: np.ndarray
    dissipated: np.ndarray


def spring_wall_piston(t, H1, L, H2, rho_l, p0, gamma, wall_mass, stiffness, damping=0.0,
                       g=9.81, top="closed", u0=0.0) -> SpringWallSolution:
    """The piston model with a spring-mounted bottom wall (docs/METHOD.md §5.5):
    a rigid wall of mass per area m (kg/m^2) on a spring k (Pa/m) and a damper
    c (Pa s/m), at rest at s = 0 with the pressure p0 behind it (its weight
    taken by the spring's preload), under the gas column between it and the
    liquid's bottom X (per unit area, SI)::

        rho_l L X'' = p_b - p_top - rho_l L g,       X(0) = H1, X'(0) = u0 (0)
        m s''       = p0 - p_b - k s - c s',         s(0) = 0,  s'(0) = 0
        p_b = p0 (H1 / (X - s))^gamma,  p_top = p0 (H2 / (H1 + H2 - X))^gamma (closed)

    (p_top = p0 for ``top="open"``; isentropic massless gas, incompressible
    liquid). Energy per unit area::

        E = rho_l L (X'^2/2 + g X) + m s'^2/2 + k s^2/2 - p0 s
            + p0 H1^gamma (X - s)^(1-gamma)/(gamma-1) + E_top(X),
        E_top = p0 H2^gamma (H1 + H2 - X)^(1-gamma)/(gamma-1) (closed), p0 X (open)

    with dE/dt = -c s'^2: the damper's dissipation D is integrated with the
    motion, E + D is constant. A very stiff, light wall (k, m -> infinity and
    k/m fixed above the fluid's frequencies) gives the fixed-wall piston."""
    H1 = _positive("H1", H1)
    L = _positive("L", L)
    gamma = _gamma(gamma)
    m = _positive("wall_mass", wall_mass)
    k = float(stiffness)
    c = float(damping)
    if not (np.isfinite(k) and k >= 0.0):
        raise InputError("stiffness", f"must be >= 0 Pa/m (got {stiffness!r})")
    if not (np.isfinite(c) and c >= 0.0):
        raise InputError("damping", f"must be >= 0 Pa s/m (got {damping!r})")
    closed = _top(top) == "closed"
    if closed:
        H2 = _positive("H2", H2)
    M = float(rho_l) * L
    t = np.asarray(t, dtype=float)
    if t.size and not (np.all(np.isfinite(t)) and t.min() >= 0.0):
        raise InputError("t", "times must be finite and >= 0")

    def p_top(X):
        return p0 * (H2 / (H1 + H2 - X)) ** gamma if closed else p0 + 0.0 * X

    def rhs(_tt, y):
        X, V, sw, w, _ = y
        pb = p0 * (H1 / (X - sw)) ** gamma
        return [V, (pb - p_top(X)) / M - g, w, (p0 - pb - k * sw - c * w) / m, c * w * w]

    def energy(X, V, sw, w):
        e_top = (p0 * H2 ** gamma * (H1 + H2 - X) ** (1.0 - gamma) / (gamma - 1.0) if closed
                 else p0 * X)
        return (M * (0.5 * V * V + g * X) + 0.5 * m * w * w + 0.5 * k * sw * sw - p0 * sw
                + p0 * H1 ** gamma * (X - sw) ** (1.0 - gamma) / (gamma - 1.0) + e_top)

    t_end = float(t.max()) if t.size and t.max() > 0.0 else 1.0
    # the wall's own period sqrt(m/k) may be far shorter than the piston's:
    # the step is left to the error control (rtol 1e-10) with a bound per
    # 1/200 of the span, as for the moving wall
    e_scale = abs(energy(H1, float(u0), 0.0, 0.0)) + M * g * H1
    sol = solve_ivp(rhs, (0.0, t_end), [H1, float(u0), 0.0, 0.0, 0.0], method=_METHOD, rtol=_RTOL,
                    atol=[_ATOL * H1, _ATOL * H1, _ATOL * H1, _ATOL * H1, _ATOL * e_scale],
                    dense_output=True, max_step=t_end / 200)
    if sol.status < 0:
        raise RuntimeError(f"spring-wall piston ODE failed at t = {sol.t[-1]:.6g} s: "
                           f"{sol.message}")
    X, V, sw, w, D = sol.sol(t.ravel()).reshape(5, *t.shape)
    return SpringWallSolution(t=t, X=X, V=V, s=sw, w=w, p_b=p0 * (H1 / (X - sw)) ** gamma,
                              energy=energy(X, V, sw, w), dissipated=D)


def spring_wall_linear_modes(H1, L, H2, rho_l, p0, gamma, wall_mass, stiffness,
                             top="closed") -> np.ndarray:
    """Angular eigenfrequencies (rad/s, ascending) of the undamped spring-wall
    piston linearised about a rest state at p0 (no gravity): with the gas
    stiffnesses k1 = gamma p0/H1 (between wall and liquid) and k2 = gamma p0/H2
    (above the liquid; 0 for an open top), masses M = rho_l L and m,

        M x'' = -k1 (x - s) - k2 x,     m s'' = k1 (x - s) - k s,

    the roots of det(K - omega^2 diag(M, m)) = 0."""
    k1 = gamma * p0 / _positive("H1", H1)
    k2 = gamma * p0 / _positive("H2", H2) if _top(top) == "closed" else 0.0
    M = float(rho_l) * _positive("L", L)
    m = _positive("wall_mass", wall_mass)
    K = np.array([[k1 + k2, -k1], [-k1, k1 + float(stiffness)]])
    Minv_sqrt = np.diag([M ** -0.5, m ** -0.5])
    lam = np.linalg.eigvalsh(Minv_sqrt @ K @ Minv_sqrt)
    return np.sqrt(lam)


@dataclass(frozen=True)
class GasColumnReference:
    """Piston-model reference of the SPH 1D gas column (docs/METHOD.md §5, §8.1)."""

    p0: float           # Pa, ullage pressure rho_g c_g^2 / gamma
    S: float            # impact number rho_l g liquid / p0
    r: float | None     # gas_above / gas_below (None: open top)
    t_peak: float       # s, first bottom-pressure peak
    p_peak: float       # Pa, absolute
    period: float       # s, period of the undamped oscillation (2 t_peak)
    gas_below: float
    liquid: float
    gas_above: float
    rho_l: float
    gamma: float
    g: float
    top: str

    def pressure(self, t):
        """Absolute bottom pressure (Pa) at times ``t`` (s)."""
        return piston_bottom_pressure(t, self.gas_below, self.liquid, self.gas_above,
                                      self.rho_l, self.p0, self.gamma, self.g, self.top)


def gas_column_reference(gas_below, liquid, gas_above, rho_l, rho_g, c_g, gamma,
                         g=9.81, top="closed") -> GasColumnReference:
    """Piston-model reference for a gas column case (lengths in m, fluids SI).

    The liquid height is the geometric one: for R1 (8 m) this gives
    S = 1.0115, not the 1.01 of Table 1 (which needs 7.988 m).
    """
    _positive("gas_below", gas_below)
    _positive("liquid", liquid)
    if _top(top) == "closed":
        _positive("gas_above", gas_above)
    p0 = perfect_gas_p0(rho_g, c_g, gamma)
    H1, S, gamma, r, rate = _dimensionless(gas_below, liquid, gas_above, rho_l, p0, gamma, g, top)
    tau_peak, p_peak = piston_first_peak(S, gamma, r)
    return GasColumnReference(
        p0=p0, S=S, r=r, t_peak=tau_peak / rate, p_peak=p0 * p_peak,
        period=2.0 * tau_peak / rate, gas_below=H1, liquid=float(liquid),
        gas_above=float(gas_above), rho_l=float(rho_l), gamma=gamma, g=float(g), top=top,
    )


def cantilever_elastica(load_number: float):
    """The inextensible elastica of a cantilever under a tip load of fixed
    direction, perpendicular to the undeformed beam (docs/METHOD.md §5.6):
    with s the arc length over L, theta(s) the slope and k = P L^2 / EI,

        theta'' = -k cos theta,   theta(0) = 0,   theta'(1) = 0 (no tip moment)

    (boundary-value problem, scipy solve_bvp, tolerance 1e-10). Returns
    (u/L, w/L, theta_tip): the tip's shortening along the beam, its deflection
    along the load, its rotation. Tabulated by Mattiasson (1981) from the
    elliptic-integral solution (Bisshopp & Drucker 1945)."""
    from scipy.integrate import solve_bvp
    k = float(load_number)
    if not (np.isfinite(k) and k >= 0.0):
        raise InputError("load_number", f"must be >= 0 (P L^2 / EI; got {load_number!r})")
    s = np.linspace(0.0, 1.0, 201)

    def rhs(_s, y):       # y = (theta, theta', x, w)
        return np.vstack([y[1], -k * np.cos(y[0]), np.cos(y[0]), np.sin(y[0])])

    def bc(ya, yb):
        return np.array([ya[0], yb[1], ya[2], ya[3]])

    guess = np.zeros((4, s.size))
    guess[0] = 0.5 * k * s * (2.0 - s) / (1.0 + 0.5 * k)
    guess[2] = s
    sol = solve_bvp(rhs, bc, s, guess, tol=1e-10, max_nodes=100000)
    if not sol.success:
        raise RuntimeError(f"elastica BVP failed: {sol.message}")
    th, _, x, w = sol.sol(1.0)
    return 1.0 - float(x), float(w), float(th)
