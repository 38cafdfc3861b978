"""Reference model of an entrapped gas pocket (docs/METHOD.md §5.2): a 2D
Rayleigh-Plesset equation for a cylindrical pocket in an incompressible
liquid annulus, the outer gas of a closed tank as an isentropic reservoir.
Pure numpy/scipy; tested on its own (tests/workflow/test_pocket_theory.py).

Geometry, per unit depth: pocket radius R(t), liquid annulus R < r < S(t),
outer gas filling the rest of a closed tank of area A_T (a square of side
L: A_T = L^2). The liquid is incompressible, so its area is conserved,

    S^2 - R^2 = B = S0^2 - R0^2,

and its flow is radial and irrotational, u(r) = R R'/r. Its kinetic energy
per unit depth is

    T = 1/2 rho int_R^S u^2 2 pi r dr = pi rho (R R')^2 ln(S/R).

The gases are isentropic with the area per unit depth as their volume
(gamma_p of the pocket gas, gamma of the outer gas; the same by default):

    pocket        p_g = p_g0 (R0/R)^(2 gamma_p)          (area pi R^2)
    outer gas     p_o = p_o0 (A_o0/A_o)^gamma,  A_o = A_T - pi S^2

With X = R^2/2 (so X' = R R' and the pocket area is 2 pi X), the work of
the gases on the liquid is (p_g - p_o) 2 pi dX, and Lagrange's equation for
T = pi rho f(X) X'^2, f = ln(S/R) = 1/2 ln(1 + B/(2X)), gives the 2D
Rayleigh-Plesset equation

    rho [ f(X) X'' + 1/2 f'(X) X'^2 ] = p_g(X) - p_o(X),
    f'(X) = -B / (2X (2X + B)).

Its first integral (checked by the tests) is

    E = pi rho f X'^2 + p_g A_g/(gamma_p - 1) + p_o A_o/(gamma - 1),

the liquid's kinetic energy plus the gases' internal energies. Started at
rest from a pocket pressure above the surrounding p0 the motion is a
periodic expansion-compression about the equilibrium radius R_e (where
p_g = p_o), with the turning points R0 and R_max.

Linear frequency about R_e (equilibrium pressure p_e, S_e^2 = R_e^2 + B,
A_oe = A_T - pi S_e^2):

    omega^2 = 2 p_e (gamma_p/R_e^2 + gamma pi/A_oe) / (rho ln(S_e/R_e)),

the pocket's stiffness 2 gamma_p p_e/R_e^2 (per unit of X) plus the outer
reservoir's 2 pi gamma p_e/A_oe, against the annulus' inertia
rho ln(S/R). For an open (infinite) reservoir, A_oe -> inf: the 2D
counterpart of Minnaert's bubble frequency, omega^2 = 2 gamma p/(rho R^2 ln(S/R)).

Assumptions to keep in mind when comparing with SPH: the liquid is
incompressible (the SPH liquid has c = 1500 m/s: the annulus' acoustic
frequency ~c/(S - R) is ~200 times the pocket frequency), inviscid, without
surface tension and gravity; the gases are uniform (their sound crossing
times are short next to the period) and isentropic (no heat exchange).

Shape stability (docs/METHOD.md §5.2). The radial motion is a solution, not
necessarily a stable one. A shape mode r = R + a(t) cos(n theta) of the
pocket's surface (liquid potential R R' ln r + b r^-n cos(n theta), uniform
gas pressure at the surface, linearised) obeys

    a'' + 2 (R'/R) a' - (n - 1) (R''/R) a = 0,

the cylindrical counterpart of Plesset's (1954) equation for a spherical
bubble (3 R'/R there), in an unbounded liquid without surface tension (the
outer free surface at S changes b by a relative (R/S)^(2n)). Where R'' > 0 --
the gas accelerating the liquid outwards at the start, and decelerating it at
every recompression -- the heavy liquid is pushed by the light gas and the
modes grow (Rayleigh-Taylor); the periodic R(t) makes the growth parametric.
The liquid's outer surface r = S + b cos(n theta) (the gas outside, potential
b r^n cos(n theta) inside) obeys, by the same steps,

    b'' + 2 (S'/S) b' + (n + 1) (S''/S) b = 0,

and grows where S'' < 0: while the pocket's expansion is braked and its
collapse accelerated, the phases in which the pocket's surface is stable.
``shape_mode`` integrates either along a prescribed motion; ``pocket_shape_mode``
along this module's R(t) (``surface = "pocket"`` or ``"outer"``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

__all__ = ["Pocket", "equilibrium_radius", "linear_frequency", "solve", "energy",
           "shape_mode", "pocket_shape_mode", "cycle_amplification"]


@dataclass(frozen=True)
class Pocket:
    """A cylindrical pocket problem, per unit depth (SI units)."""
    R0: float           # initial pocket radius, m
    S0: float           # initial outer radius of the liquid annulus, m
    area_tank: float    # tank area, m^2 (full disc equivalent; L^2 for a square of side L)
    rho: float          # liquid density, kg/m^3
    p_pocket: float     # initial pocket pressure, Pa
    p0: float           # initial outer gas pressure, Pa
    gamma: float        # ratio of specific heats of the outer gas
    gamma_pocket: float | None = None   # of the pocket gas (None: the same)

    def __post_init__(self):
        if not (0 < self.R0 < self.S0 and math.pi * self.S0 ** 2 < self.area_tank):
            raise ValueError("need 0 < R0 < S0 and pi S0^2 < area_tank")
        if min(self.rho, self.p_pocket, self.p0) <= 0 or min(self.gamma, self.gp) <= 1:
            raise ValueError("need positive rho, pressures and gamma > 1")

    @property
    def gp(self) -> float:
        """gamma of the pocket gas."""
        return self.gamma if self.gamma_pocket is None else self.gamma_pocket

    @property
    def B(self) -> float:
        """S^2 - R^2, conserved (liquid area / pi)."""
        return self.S0 ** 2 - self.R0 ** 2

    @property
    def area_outer0(self) -> float:
        return self.area_tank - math.pi * self.S0 ** 2

    # ---- state functions of R
    def S(self, R):
        return np.sqrt(np.asarray(R, dtype=float) ** 2 + self.B)

    def p_gas(self, R):
        """Pocket pressure at radius R (isentropic, area ~ R^2)."""
        return self.p_pocket * (self.R0 / np.asarray(R, dtype=float)) ** (2 * self.gp)

    def area_outer(self, R):
        return self.area_tank - math.pi * self.S(R) ** 2

    def p_outer(self, R):
        """Outer gas pressure at pocket radius R (isentropic reservoir)."""
        return self.p0 * (self.area_outer0 / self.area_outer(R)) ** self.gamma


def equilibrium_radius(pk: Pocket) -> float:
    """R_e where the pocket and the outer gas pressures are equal."""
    def f(R):
        return float(pk.p_gas(R) - pk.p_outer(R))
    hi = math.sqrt((pk.area_tank / math.pi) - pk.B) * (1 - 1e-12)   # outer gas area -> 0
    return brentq(f, 1e-9 * pk.R0, hi, xtol=1e-15 * pk.R0, rtol=4 * np.finfo(float).eps)


def linear_frequency(pk: Pocket) -> float:
    """Angular frequency omega (rad/s) of small oscillations about R_e (module docstring)."""
    Re = equilibrium_radius(pk)
    pe = float(pk.p_gas(Re))
    Se = float(pk.S(Re))
    Aoe = float(pk.area_outer(Re))
    stiff = 2 * pe * (pk.gp / Re ** 2 + pk.gamma * math.pi / Aoe)
    return math.sqrt(stiff / (pk.rho * math.log(Se / Re)))


def _rhs(t, y, pk: Pocket):
    X, V = y
    R = math.sqrt(2 * X)
    f = 0.5 * math.log1p(pk.B / (2 * X))
    fp = -pk.B / (2 * X * (2 * X + pk.B))
    acc = ((float(pk.p_gas(R)) - float(pk.p_outer(R))) / pk.rho - 0.5 * fp * V * V) / f
    return [V, acc]


def energy(pk: Pocket, R, Rdot):
    """First integral E (J per metre of depth) at radius R and rate R'."""
    R = np.asarray(R, dtype=float)
    X_dot = R * np.asarray(Rdot, dtype=float)
    f = np.log(pk.S(R) / R)
    return (math.pi * pk.rho * f * X_dot ** 2 + pk.p_gas(R) * math.pi * R ** 2 / (pk.gp - 1.0)
            + pk.p_outer(R) * pk.area_outer(R) / (pk.gamma - 1.0))


@dataclass
class PocketSolution:
    t: np.ndarray
    R: np.ndarray
    Rdot: np.ndarray
    p_gas: np.ndarray
    p_outer: np.ndarray
    period: float          # time of the second turning point (back at R0), s
    R_max: float           # first maximum of R (the first turning point), m
    p_min: float           # pocket pressure at R_max, Pa


def solve(pk: Pocket, t_end: float, n: int = 2001, rtol: float = 1e-11) -> PocketSolution:
    """R(t) from rest at R0 (DOP853) sampled at n times in [0, t_end]; the
    period is found from the events R' = 0 (two turning points per period)."""
    y0 = [0.5 * pk.R0 ** 2, 0.0]

    def turn(t, y, pk):
        return y[1]
    turn.direction = 0
    t = np.linspace(0.0, t_end, n)
    sol = solve_ivp(_rhs, (0.0, t_end), y0, method="DOP853", t_eval=t, args=(pk,),
                    rtol=rtol, atol=1e-14 * pk.R0 ** 2, events=turn)
    if not sol.success:
        raise RuntimeError(f"pocket model: {sol.message}")
    X, V = sol.y
    R = np.sqrt(2 * X)
    Rdot = V / R
    keep = sol.t_events[0] > 1e-9 * t_end          # not the start (at rest)
    ev, ye = sol.t_events[0][keep], sol.y_events[0][keep]
    period = float(ev[1]) if ev.size >= 2 else math.nan
    R_max = math.sqrt(2 * float(ye[0][0])) if ev.size >= 1 else math.nan
    p_min = float(pk.p_gas(R_max)) if ev.size >= 1 else math.nan
    return PocketSolution(t, R, Rdot, pk.p_gas(R), pk.p_outer(R), period, R_max, p_min)


@dataclass
class ShapeMode:
    """A shape mode n of the pocket's surface along a radial motion R(t),
    started as a(0) = 1, a'(0) = 0 (the amplitude is relative to its start)."""
    n: int
    t: np.ndarray
    R: np.ndarray
    a: np.ndarray          # a(t) / a(0)
    adot: np.ndarray       # a'(t) / a(0), 1/s
    t_extrema: np.ndarray  # times of a' = 0 (the extrema of a, located by events)
    a_extrema: np.ndarray  # a there
    dense: object = None   # a(t) between the samples (the integrator's dense output)


#: The growth factor of the shape equation per surface: -(n - 1) for the pocket's
#: (liquid outside), +(n + 1) for the liquid's outer surface (liquid inside).
SURFACES = {"pocket": lambda n: -(n - 1), "outer": lambda n: n + 1}


def _shape_rhs(n, R, Rd, Rdd, a, ad, surface="pocket"):
    """(a', a'') of a'' + 2 (R'/R) a' + k_n (R''/R) a = 0, k_n = -(n - 1) for the
    pocket's surface and n + 1 for the outer one (module docstring)."""
    return ad, -2.0 * Rd / R * ad - SURFACES[surface](n) * Rdd / R * a


def _mode_solution(n, surface, rhs, y0, ia, t_end, n_out, rtol, atol, radius) -> ShapeMode:
    """Integrate ``rhs`` from ``y0`` (the mode's a, a' at rows ia, ia + 1) with
    DOP853 on n_out samples of [0, t_end], the extrema of a by the event a' = 0
    and the dense output kept; ``radius(sol)``: the surface's radius at the
    samples."""
    if n < 1 or surface not in SURFACES:
        raise ValueError("need a mode number n >= 1 and surface 'pocket' or 'outer'")

    def turn(t, y):
        return y[ia + 1]
    t = np.linspace(0.0, t_end, n_out)
    sol = solve_ivp(rhs, (0.0, t_end), y0, method="DOP853", t_eval=t, rtol=rtol, atol=atol,
                    events=turn, dense_output=True)
    if not sol.success:
        raise RuntimeError(f"shape mode: {sol.message}")
    return ShapeMode(n, t, radius(sol), sol.y[ia], sol.y[ia + 1], sol.t_events[0],
                     sol.y_events[0][:, ia], lambda tt: sol.sol(tt)[ia])


def shape_mode(n: int, t_end: float, radius, n_out: int = 2001,
               rtol: float = 1e-10, surface: str = "pocket") -> ShapeMode:
    """Mode n of a surface (``surface``: "pocket", liquid outside, or "outer",
    liquid inside) along a prescribed motion: ``radius(t)`` returns (R, R', R'')."""
    def rhs(t, y):
        R, Rd, Rdd = radius(t)
        return _shape_rhs(n, R, Rd, Rdd, y[0], y[1], surface)
    return _mode_solution(n, surface, rhs, [1.0, 0.0], 0, t_end, n_out, rtol, 1e-12,
                          lambda sol: np.array([radius(ti)[0] for ti in sol.t]))


def pocket_shape_mode(pk: Pocket, n: int, t_end: float, n_out: int = 2001,
                      rtol: float = 1e-11, surface: str = "pocket") -> ShapeMode:
    """Mode n of the pocket's surface (or of the liquid's outer surface,
    ``surface = "outer"``) along the model's motion from rest at R0, integrated
    together with the Rayleigh-Plesset equation: with X = R^2/2 and V = X' =
    R R' = S S', R'' = (V' - R'^2)/R and S'' = (V' - S'^2)/S, S^2 = 2X + B.
    ``ShapeMode.R`` is the radius of that surface."""
    B = pk.B if surface == "outer" else 0.0

    def rhs(t, y):
        X, V, a, ad = y
        dX, acc = _rhs(t, (X, V), pk)
        R = math.sqrt(2.0 * X + B)           # the pocket's radius, or S
        Rd = V / R
        da, dad = _shape_rhs(n, R, Rd, (acc - Rd * Rd) / R, a, ad, surface)
        return [dX, acc, da, dad]
    return _mode_solution(n, surface, rhs, [0.5 * pk.R0 ** 2, 0.0, 1.0, 0.0], 2, t_end, n_out,
                          rtol, 1e-14 * pk.R0 ** 2, lambda sol: np.sqrt(2.0 * sol.y[0] + B))


def cycle_amplification(mode: ShapeMode, period: float) -> list[float]:
    """The largest |a|/a(0) in each full period [k T, (k+1) T] within the mode's
    times: over its extrema (a' = 0, exact to the integrator's tolerance), the
    samples and the period's ends (the collapses, where |a| is often still rising)."""
    ends = np.arange(1, int(mode.t[-1] / period * (1 + 1e-12)) + 1) * period
    ends = ends[ends <= mode.t[-1]]
    t = np.concatenate([mode.t, mode.t_extrema, ends])
    a = np.abs(np.concatenate([mode.a, mode.a_extrema, mode.dense(ends)]))
    out = []
    k = 0
    while (k + 1) * period <= mode.t[-1] * (1 + 1e-12):
        m = (t >= k * period) & (t <= (k + 1) * period)
        out.append(float(a[m].max()))
        k += 1
    return out
