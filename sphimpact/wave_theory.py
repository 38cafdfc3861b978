"""Wave impact with an entrapped gas pocket: the Bagnold-type pocket model
and the analysis of a run's pocket and wall traces (docs/METHOD.md §5.4,
§8.6). Pure numpy/scipy.

Pocket model. After closure the pocket (area A per unit depth, mean
pressure p) is a mass-less isentropic gas spring, p = p_c (A_c / A)^gamma,
compressed by the liquid around it. The liquid's motion is the potential
flow of a line source of strength dA/dt at the pocket: against the wall
(a symmetry plane) it is half of a full source of strength 2 dA/dt, and the
free surface at a distance D above the pocket's centre, where the pressure
is the ambient one (phi = 0), acts as its image sink. The kinetic energy of
that flow in the liquid outside the pocket's equivalent half disc (radius
R, A = pi R^2 / 2) is

    T = (1/2) M(A) (dA/dt)^2,    M(A) = rho ln(2 D / R) / pi

(per unit depth; the full source near a free surface has T = rho q^2
ln(2D/R) / (4 pi), halved by the wall, with q = 2 dA/dt). Lagrange's
equation with the work (p - p_a) dA of the pressures inside and outside:

    M A'' + (1/2) M'(A) A'^2 = p(A) - p_a,    M'(A) = -rho / (2 pi A)

started at closure from the measured (A_c, dA/dt_c, p_c), p_a the ambient
gas pressure. First integral E = M A'^2 / 2 + p A / (gamma - 1) + p_a A.
Linear frequency about the equilibrium A_e (p(A_e) = p_a):

    omega^2 = gamma p_a / (A_e M(A_e)) = pi gamma p_a / (rho A_e ln(2D/R_e)).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["BagnoldPocket", "solve_pocket", "linear_frequency", "pocket_cycles", "wall_impulse"]


@dataclass(frozen=True)
class BagnoldPocket:
    A_c: float          # m^2, pocket area at closure (per unit depth)
    dA_c: float         # m^2/s, its rate at closure (< 0: compressing)
    p_c: float          # Pa, pocket pressure at closure
    p_a: float          # Pa, ambient pressure outside the liquid
    rho: float          # kg/m^3, liquid density
    gamma: float        # the gas' polytropic exponent
    D: float            # m, depth of the pocket's centre below the free surface

    def pressure(self, A):
        return self.p_c * (self.A_c / np.asarray(A, dtype=float)) ** self.gamma

    def mass(self, A):
        """M(A) = rho ln(2D/R) / pi, R = sqrt(2 A / pi) (module docstring)."""
        R = np.sqrt(2.0 * np.asarray(A, dtype=float) / math.pi)
        return self.rho * np.log(2.0 * self.D / R) / math.pi

    def energy(self, A, dA):
        return (0.5 * self.mass(A) * dA ** 2 + self.pressure(A) * A / (self.gamma - 1.0)
                + self.p_a * A)

    def equilibrium_area(self):
        return self.A_c * (self.p_c / self.p_a) ** (1.0 / self.gamma)


def linear_frequency(pk: BagnoldPocket) -> float:
    """omega (rad/s) of small oscillations about the equilibrium area."""
    Ae = pk.equilibrium_area()
    return math.sqrt(pk.gamma * pk.p_a / (Ae * float(pk.mass(Ae))))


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
        A, dA = y
        M = float(pk.mass(A))
        dM = -pk.rho / (2.0 * math.pi * A)
        return [dA, (float(pk.pressure(A)) - pk.p_a - 0.5 * dM * dA * dA) / M]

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
    maxima (each the largest value between two crossings of its mean), the
    first maximum and the mean period between maxima."""
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    ok = np.isfinite(p)
    if not ok.any():
        return {}
    k0 = int(np.argmax(ok))
    tt, pp = t[k0:], p[k0:]
    fin = np.isfinite(pp)
    tt, pp = tt[fin], pp[fin]
    mean = 0.5 * (pp.max() + pp.min()) if pp.size else math.nan
    above = pp > mean
    # runs of 'above': one maximum per run
    edges = np.flatnonzero(np.diff(above.astype(np.int8)) != 0) + 1
    bounds = np.concatenate(([0], edges, [pp.size]))
    peaks = [int(a + np.argmax(pp[a:b])) for a, b in zip(bounds[:-1], bounds[1:]) if above[a]]
    out = {"pocket_closed_at": float(tt[0]), "pocket_peaks": len(peaks)}
    if peaks:
        out.update(pocket_p_max=float(pp[peaks[0]]), pocket_t_max=float(tt[peaks[0]]))
    if len(peaks) > 1:
        out["pocket_period"] = float((tt[peaks[-1]] - tt[peaks[0]]) / (len(peaks) - 1))
    return out


def wall_impulse(t, z, wp, p0) -> float:
    """Impulse of the gauge pressure on the wall per unit width (N s/m):
    the integral over the gauges' height and the run's time of p - p0
    (trapezoids; NaN samples count as p0)."""
    g = np.nan_to_num(np.asarray(wp, dtype=float) - p0, nan=0.0)
    force = np.trapezoid(g, np.asarray(z, dtype=float), axis=0)
    return float(np.trapezoid(force, np.asarray(t, dtype=float)))
