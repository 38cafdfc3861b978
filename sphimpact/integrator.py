"""Explicit Runge-Kutta integrators as coefficient tables (TrixiParticles style).

Each scheme is a Butcher table (a, b, c); the compiled stepper (rhs.stepper)
runs any table on the packed state Y = (x, omega, m, q) with the right-hand
side of rhs.py, through ``stage_state`` and ``rk_update``:

    K_s = L(Y^n + dt sum_{l<s} a_sl K_l),    Y^{n+1} = Y^n + dt sum_s b_s K_s

SSP-RK3 (Shu & Osher 1988) is stored in its equivalent Butcher form.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit



@dataclass(frozen=True)
class ButcherTable:
    name: str
    a: tuple            # lower-triangular stage coefficients
    b: tuple            # weights
    c: tuple            # nodes
    cfl_max: float      # largest CFL accepted as input in 1D: just under the measured
                        # stability limit with MUSCL (reports/stability/cfl_limits.md:
                        # rk4 1.87, ssprk3 1.68; first order 1.62 / 1.40; 2D two-phase
                        # cfl_limits_2d.md: rk4 0.92 / 0.77, ssprk3 0.83 / 0.71)
    cfl_default: float
    cfl_max_fo: float   # the same without MUSCL (first order)
    cfl_max_2d: float   # 2D, two phases (reports/stability/cfl_limits_2d.md: the gas-liquid
    cfl_max_2d_fo: float  # interface halves the 1D limit), with MUSCL / first order

    def cfl_limit(self, dim: int, muscl: bool = True) -> float:
        """Largest CFL accepted for a scene of dimension ``dim``."""
        if dim == 1:
            return self.cfl_max if muscl else self.cfl_max_fo
        return self.cfl_max_2d if muscl else self.cfl_max_2d_fo


# Classical fourth-order Runge-Kutta.
RK4 = ButcherTable(
    name="rk4",
    a=((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)),
    b=(1 / 6, 1 / 3, 1 / 3, 1 / 6),
    c=(0.0, 0.5, 0.5, 1.0),
    cfl_max=1.85,
    cfl_default=1.0,
    cfl_max_fo=1.6,
    cfl_max_2d=0.9,
    cfl_max_2d_fo=0.75,
)

# Shu-Osher SSP-RK3 written as a Butcher table:
# Y1 = Yn + dt L(Yn); Y2 = 3/4 Yn + 1/4 (Y1 + dt L(Y1)); Yn+1 = 1/3 Yn + 2/3 (Y2 + dt L(Y2)).
SSPRK3 = ButcherTable(
    name="ssprk3",
    a=((), (1.0,), (0.25, 0.25)),
    b=(1 / 6, 1 / 6, 2 / 3),
    c=(0.0, 1.0, 0.5),
    cfl_max=1.65,
    cfl_default=0.8,
    cfl_max_fo=1.38,
    cfl_max_2d=0.82,
    cfl_max_2d_fo=0.7,
)

INTEGRATORS = {t.name: t for t in (RK4, SSPRK3)}


def table_arrays(table: ButcherTable):
    """(a, b) as dense float arrays for the compiled stepper."""
    ns = len(table.b)
    a = np.zeros((ns, ns))
    for s, row in enumerate(table.a):
        a[s, :len(row)] = row
    return a, np.array(table.b, dtype=float)


@njit(cache=True)
def time_step(h, c, u, v0, cfl, grav):
    """dt = C min_i h_i/(c_i + |u_i - v0_i|), and dt <= 0.25 sqrt(h/g) (PHYSICS.md §2)."""
    d = u.shape[0]
    dt = 1e300
    hmin = 1e300
    for i in range(h.shape[0]):
        rel = 0.0
        for a in range(d):
            rel += (u[a, i] - v0[a, i]) ** 2
        v = h[i] / (c[i] + np.sqrt(rel))
        if v < dt:
            dt = v
        if h[i] < hmin:
            hmin = h[i]
    dt *= cfl
    if grav > 0.0:
        dg = 0.25 * np.sqrt(hmin / grav)
        if dg < dt:
            dt = dg
    return dt


@njit(cache=True)
def stage_state(y, ks, rk_a, s, dt, ystage):
    """ystage = Y^n + dt sum_{l<s} a_sl K_l (zero coefficients skipped)."""
    nr = y.shape[0]
    n = y.shape[1]
    for r in range(nr):
        for i in range(n):
            ystage[r, i] = y[r, i]
    for l in range(s):
        if rk_a[s, l] != 0.0:
            f = dt * rk_a[s, l]
            for r in range(nr):
                for i in range(n):
                    ystage[r, i] += f * ks[l, r, i]


@njit(cache=True)
def rk_update(y, ks, rk_b, dt):
    """Y^{n+1} = Y^n + dt sum_s b_s K_s, in place."""
    nr = y.shape[0]
    n = y.shape[1]
    for s in range(rk_b.shape[0]):
        f = dt * rk_b[s]
        for r in range(nr):
            for i in range(n):
                y[r, i] += f * ks[s, r, i]
