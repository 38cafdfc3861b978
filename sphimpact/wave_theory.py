"""Wave impact with an entrapped gas pocket: the Bagnold-type pocket model
and the analysis of a run's pocket and wall traces (docs/METHOD.md §5.4,
§8.6). Pure numpy/scipy.

Pocket model. After closure the pocket (area A per unit depth, mean
pressure p) is a mass-less isentropic gas spring, p = p_c (A_c / A)^gamma,
working against the liquid around it. The liquid's motion is the potential
flow driven by the pocket's area change: phi = 0 on the free surfaces,
dphi/dn = 0 on the walls, a uniform outflow dA/dt through the pocket's
boundary; its kinetic energy is T = M (dA/dt)^2 / 2 with the effective
(added) mass M of the area mode (:func:`added_mass`, computed on the liquid
region at closure). Raising the liquid above the pocket (its centroid a
height D below the free surface of the crest) costs the hydrostatic head,
so the pocket works against p_e = p_a + rho g D. Lagrange's equation (M
taken constant over the oscillation):

    M A'' = p(A) - p_e,    A(0) = A_c, A'(0) = A'_c (measured at closure)

first integral E = M A'^2 / 2 + p A / (gamma - 1) + p_e A; linear frequency
about the equilibrium A_e = A_c (p_c / p_e)^(1/gamma):

    omega^2 = gamma p_e / (A_e M).

Estimate of M for a half disc of radius R on the wall (A = pi R^2 / 2) at a
depth D below a straight free surface: half of a line source of strength
2 dA/dt and its image sink across the surface,

    M = rho ln(2 D / R) / pi                               (:func:`half_source_mass`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["BagnoldPocket", "solve_pocket", "linear_frequency", "half_source_mass",
           "added_mass", "pocket_cycles", "pocket_pulse", "wall_impulse"]


def half_source_mass(A: float, D: float, rho: float) -> float:
    """M = rho ln(2 D / R) / pi, R = sqrt(2 A / pi) (module docstring)."""
    R = math.sqrt(2.0 * A / math.pi)
    return rho * math.log(2.0 * D / R) / math.pi


@dataclass(frozen=True)
class BagnoldPocket:
    A_c: float          # m^2, pocket area at closure (per unit depth)
    dA_c: float         # m^2/s, its rate at closure (< 0: compressing)
    p_c: float          # Pa, pocket pressure at closure
    p_e: float          # Pa, the pressure it works against: ambient + rho g D
    M: float            # kg/m^2, effective mass of the area mode
    gamma: float        # the gas' polytropic exponent

    def pressure(self, A):
        return self.p_c * (self.A_c / np.asarray(A, dtype=float)) ** self.gamma

    def energy(self, A, dA):
        return (0.5 * self.M * dA ** 2 + self.pressure(A) * A / (self.gamma - 1.0)
                + self.p_e * A)

    def equilibrium_area(self):
        return self.A_c * (self.p_c / self.p_e) ** (1.0 / self.gamma)


def linear_frequency(pk: BagnoldPocket) -> float:
    """omega (rad/s) of small oscillations about the equilibrium area."""
    return math.sqrt(pk.gamma * pk.p_e / (pk.equilibrium_area() * pk.M))


@dataclass(frozen=True)
class PocketSolution:
    t: np.ndarray
    A: np.ndarray
    p: np.ndarray
    p_max: float        # Pa, first pressure maximum
    t_max: float        # s after closure
    period: float       # s, between the first two pressure maxima (nan if not reached)


def solve_pocket(pk: BagnoldPocket, t_end: float, n: int = 4001) -> PocketSolution:
    """The pocket model from closure (t = 0) to t_end (DOP853, rtol 1e-10)."""
    def rhs(_t, y):
        return [y[1], (float(pk.pressure(y[0])) - pk.p_e) / pk.M]

    def turn(_t, y):        # dA/dt = 0 from below: a pressure maximum (area minimum)
        return y[1]
    turn.direction = 1.0
    sol = solve_ivp(rhs, (0.0, t_end), [pk.A_c, pk.dA_c], method="DOP853", rtol=1e-10,
                    atol=[1e-12 * pk.A_c, 1e-12 * max(abs(pk.dA_c), pk.A_c)], dense_output=True,
                    events=turn)
    t = np.linspace(0.0, t_end, n)
    A = sol.sol(t)[0]
    tm = sol.t_events[0]
    p_at = [float(pk.pressure(sol.sol(x)[0])) for x in tm]
    return PocketSolution(t, A, pk.pressure(A), p_at[0] if p_at else math.nan,
                          float(tm[0]) if len(tm) else math.nan,
                          float(tm[1] - tm[0]) if len(tm) > 1 else math.nan)


def pocket_cycles(t, p) -> dict:
    """The pocket pressure trace's closure (first finite value), its pressure
    maxima (scipy's find_peaks, prominence 5 % of the trace's range: the
    oscillation decays), the first maximum, the first period (between the
    first two maxima) and the mean period between maxima."""
    from scipy.signal import find_peaks
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    ok = np.isfinite(p)
    if not ok.any():
        return {}
    tt, pp = t[ok], p[ok]
    peaks = find_peaks(pp, prominence=0.05 * (pp.max() - pp.min()))[0]
    out = {"pocket_closed_at": float(tt[0]), "pocket_peaks": len(peaks)}
    if len(peaks):
        out.update(pocket_p_max=float(pp[peaks[0]]), pocket_t_max=float(tt[peaks[0]]))
    if len(peaks) > 1:
        out["pocket_first_period"] = float(tt[peaks[1]] - tt[peaks[0]])
        out["pocket_period"] = float((tt[peaks[-1]] - tt[peaks[0]]) / (len(peaks) - 1))
    return out


def pocket_pulse(t, p, p0, cyc=None) -> dict:
    """The pressure impulse of the pocket's first compression (Pa s): the
    integral of p - p0 from the closure (first finite value) until p falls
    back below p0 after its first maximum (trapezoids), and the time the
    pulse ends (``pocket_pulse_end``: the window of wall_impulse's t0, t1 for
    the wall's impulse over the same pulse). Empty when the pocket never
    closes or never peaks. ``cyc``: pocket_cycles(t, p) if the caller has it."""
    cyc = pocket_cycles(t, p) if cyc is None else cyc
    if "pocket_t_max" not in cyc:
        return {}
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    ok = np.isfinite(p)
    tt, g = t[ok], p[ok] - p0
    k = int(np.searchsorted(tt, cyc["pocket_t_max"]))
    below = np.flatnonzero(g[k:] < 0.0)
    e = k + int(below[0]) if below.size else tt.size
    return {"pocket_impulse": float(np.trapezoid(g[:e], tt[:e])),
            "pocket_pulse_end": float(tt[e - 1])}


def wall_impulse(t, z, wp, p0, t0=-np.inf, t1=np.inf) -> float:
    """Impulse of the gauge pressure on the wall per unit width (N s/m):
    the integral over the gauges' height and over time of p - p0, the whole
    run or the samples with t0 <= t <= t1 (trapezoids; NaN samples count as p0)."""
    t = np.asarray(t, dtype=float)
    keep = (t >= t0) & (t <= t1)
    g = np.nan_to_num(np.asarray(wp, dtype=float)[:, keep] - p0, nan=0.0)
    force = np.trapezoid(g, np.asarray(z, dtype=float), axis=0)
    return float(np.trapezoid(force, t[keep]))


def added_mass(liquid, pocket, dx: float, rho: float) -> float:
    """The effective mass M (kg/m^2 per unit depth: kinetic energy M A'^2 / 2)
    of the pocket's area mode from the potential flow of the liquid around it
    (docs/METHOD.md §5.4), on a grid of square cells of side dx: ``liquid``,
    ``pocket`` (nx, ny) bool; every other cell inside the grid is ambient gas
    (a free surface, phi = 0 half a cell beyond the liquid); the grid's edges
    are walls (dphi/dn = 0). The pocket's boundary faces carry a uniform
    outflow A' / (their total length); finite volumes, five-point fluxes. By
    Green's identity T = (rho/2) * boundary integral of phi dphi/dn, which for
    A' = 1 leaves the pocket faces: M = -rho sum(phi_face) dx / P."""
    from scipy.sparse.linalg import spsolve

    from sphimpact.grid_laplace import five_point_system
    sys_ = five_point_system(liquid, ~liquid & ~pocket)
    n_face = sum((kind == 3).astype(float) for kind in sys_.faces.values())
    P = n_face.sum()              # pocket faces (times dx: the boundary's length)
    if P == 0:
        raise ValueError("no liquid cell borders the pocket")
    # outflux A' dx / (P dx) per pocket face, A' = 1; the grid's edges are walls
    phi = spsolve(sys_.A, n_face / P)
    # T = (rho/2) sum over pocket faces of phi * (-1/(P dx)) * dx, and M = 2 T
    return float(-rho * np.sum(phi * n_face) / P)
