"""Explicit Runge-Kutta integrators as coefficient tables (TrixiParticles style).

Each scheme is a Butcher table (a, b, c); ``advance`` runs any table on the
packed state Y = (x, omega, m, q) with the right-hand side of rhs.py:

    K_s = L(Y^n + dt sum_{l<s} a_sl K_l),    Y^{n+1} = Y^n + dt sum_s b_s K_s

SSP-RK3 (Shu & Osher 1988) is stored in its equivalent Butcher form.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .diagnostics import DT_COLLAPSE, record
from .eos import primitives
from .rhs import SW_GRAVITY, rhs


@dataclass(frozen=True)
class ButcherTable:
    name: str
    a: tuple            # lower-triangular stage coefficients
    b: tuple            # weights
    c: tuple            # nodes
    cfl_max: float      # largest CFL accepted as input (validation limit)
    cfl_default: float


# Classical fourth-order Runge-Kutta.
RK4 = ButcherTable(
    name="rk4",
    a=((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)),
    b=(1 / 6, 1 / 3, 1 / 3, 1 / 6),
    c=(0.0, 0.5, 0.5, 1.0),
    cfl_max=2.0,
    cfl_default=1.0,
)

# Shu-Osher SSP-RK3 written as a Butcher table:
# Y1 = Yn + dt L(Yn); Y2 = 3/4 Yn + 1/4 (Y1 + dt L(Y1)); Yn+1 = 1/3 Yn + 2/3 (Y2 + dt L(Y2)).
SSPRK3 = ButcherTable(
    name="ssprk3",
    a=((), (1.0,), (0.25, 0.25)),
    b=(1 / 6, 1 / 6, 2 / 3),
    c=(0.0, 1.0, 0.5),
    cfl_max=1.5,
    cfl_default=0.8,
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
def advance(y, t, t_end, t_stop, dt_min, cfl, grav, rk_a, rk_b, phase, eos, walls, gvec, eta,
            sw, probe_pts, lo, hi, buf, nstep):
    """Explicit RK steps from time t until t >= t_stop (the last step is cut
    to land on t_end) or the buffer is full. After each step the probes and
    diagnostics go into column nstep of ``buf`` (rows: t, dt, record()).

    Returns (t, nstep, status, bad_particle, n_pairs)."""
    d = (y.shape[0] - 2) // 2
    n = y.shape[1]
    ns = rk_b.shape[0]
    rho = np.empty(n)
    u = np.empty((d, n))
    p = np.empty(n)
    c = np.empty(n)
    h = np.empty(n)
    ks = np.empty((ns, y.shape[0], n))
    ystage = np.empty_like(y)
    col = np.empty(buf.shape[0] - 2)
    npairs = 0
    cap = buf.shape[1]
    while t < t_stop and t < t_end * (1.0 - 1e-12) and nstep + 1 < cap:
        primitives(y, phase, eos, eta, rho, u, p, c, h)
        dt = time_step(h, c, u, u, cfl, grav)
        if dt < dt_min:
            return t, nstep, DT_COLLAPSE, -1, npairs
        if t + dt > t_end:
            dt = t_end - t
        for s in range(ns):
            ystage[:] = y
            for l in range(s):
                if rk_a[s, l] != 0.0:
                    ystage += (dt * rk_a[s, l]) * ks[l]
            npairs = rhs(ystage, phase, eos, walls, gvec, eta, sw, rho, u, p, c, h, ks[s])
        for s in range(ns):
            y += (dt * rk_b[s]) * ks[s]
        t += dt
        nstep += 1
        primitives(y, phase, eos, eta, rho, u, p, c, h)
        status, bad = record(y, phase, eos, rho, p, h, grav, probe_pts, lo, hi, col)
        buf[0, nstep] = t
        buf[1, nstep] = dt
        buf[2:, nstep] = col
        if status != 0:
            return t, nstep, status, bad, npairs
    return t, nstep, 0, -1, npairs
