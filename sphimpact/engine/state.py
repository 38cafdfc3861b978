"""Named data across the compiled boundary (docs/METHOD.md §7).

Particle state. The integrated state of the particles is one packed float
array ``y`` of rows (:class:`StateLayout`)::

    x (d rows) | omega | m | q (d rows)          positions, volume, mass, momentum

so that the Runge-Kutta stages (engine/integrator.py) update every row with
one loop. The rows are named here once: Python code uses ``StateLayout(d)``
(slices and row numbers), compiled code the inline accessors ``row_omega``,
``row_mass``, ``row_momentum`` and ``particle_fields``. Other state blocks
(a moving or elastic wall, a structure) are separate arrays with their own
layout, integrated beside ``y``; adding one renumbers nothing here.

Neighbour list (:data:`NeighbourList`), work arrays (:data:`Workspace`,
generated from the effect registry: an effect's arrays are empty when it is
absent), diagnostics rows (engine/diagnostics.py ``DiagnosticRows``) and the
stepper's control block (:data:`Control`) are namedtuples, which numba passes
as typed tuples (attribute access compiles to a field load).
"""
from __future__ import annotations

from collections import namedtuple
from typing import NamedTuple

import numpy as np
from numba import njit

from sphimpact.jit import dim_tag  # noqa: F401  (re-exported)
from sphimpact.physics.effects import EFFECTS
from sphimpact.physics.eos import C0, GAMMA, PMIN, PREF, RHO0

__all__ = ["StateLayout", "row_omega", "row_mass", "row_momentum", "particle_fields", "primitives",
           "primitives_rows",
           "start_derivative",
           "dim_tag", "NeighbourList", "empty_neighbour_list", "Workspace", "workspace",
           "Control", "control"]


class StateLayout(NamedTuple):
    """Rows of the packed particle state of dimension d."""
    d: int

    @classmethod
    def from_rows(cls, n_rows: int) -> "StateLayout":
        return cls((n_rows - 2) // 2)

    @property
    def x(self) -> slice:
        return slice(0, self.d)

    @property
    def omega(self) -> int:
        return self.d

    @property
    def mass(self) -> int:
        return self.d + 1

    @property
    def momentum(self) -> slice:
        return slice(self.d + 2, 2 * self.d + 2)

    @property
    def n_rows(self) -> int:
        return 2 * self.d + 2


@njit(cache=True, inline="always")
def row_omega(d):
    """Row of the volume omega in the packed particle state."""
    return d


@njit(cache=True, inline="always")
def row_mass(d):
    return d + 1


@njit(cache=True, inline="always")
def row_momentum(d, a):
    """Row of momentum component a."""
    return d + 2 + a


@njit(cache=True, inline="always")
def particle_fields(y, d):
    """Views (x (d, n), omega, m, q (d, n)) of a packed particle state."""
    return y[:d], y[d], y[d + 1], y[d + 2:]


@njit(cache=True)
def start_derivative(v0, dy):
    """dy = 0 except dx/dt = v0 (the pair loops add the rest)."""
    d = v0.shape[0]
    for r in range(dy.shape[0]):
        for i in range(dy.shape[1]):
            dy[r, i] = v0[r, i] if r < d else 0.0


@njit(cache=True, error_model="numpy")
def primitives(y, phase, eos, eta, rho, u, p, c, h):
    """Primitive variables of the packed particle state y (engine/state.py):
    rho = m/omega, u = q/m, p(rho) (floored at the phase's p_cav, eos.PMIN), c(rho),
    h = eta omega^(1/d)."""
    primitives_rows(y, phase, eos, eta, rho, u, p, c, h, 0, y.shape[1])


@njit(cache=True, error_model="numpy")
def primitives_rows(y, phase, eos, eta, rho, u, p, c, h, i0, i1):
    """primitives of the particles [i0, i1) (a thread's chunk, engine/threads.py)."""
    d = (y.shape[0] - 2) // 2
    _, omega, mass, mom = particle_fields(y, d)
    inv_d = 1.0 / d
    for i in range(i0, i1):
        om = omega[i]
        m = mass[i]
        k = phase[i]
        r = m / om
        rho[i] = r
        for a in range(d):
            u[a, i] = mom[a, i] / m
        # p = p_ref + K (s^gamma - 1) (as eos_pressure), c = c0 s^((gamma-1)/2)
        # = c0 sqrt(s^gamma / s) (eos_sound_speed to round-off): one power
        rho0 = eos[k, RHO0]
        c0 = eos[k, C0]
        gam = eos[k, GAMMA]
        kk = rho0 * c0 * c0 / gam
        s = r / rho0
        sg = s ** gam
        pk = eos[k, PREF] + kk * (sg - 1.0)
        if pk < eos[k, PMIN]:   # [cavitation] the floor p_cav (-inf: none; NaN stays)
            pk = eos[k, PMIN]
        p[i] = pk
        c[i] = c0 * np.sqrt(sg / s)
        if d == 1:
            h[i] = eta * om
        elif d == 2:
            h[i] = eta * np.sqrt(om)
        else:
            h[i] = eta * om ** inv_d


# ---------------------------------------------------------------------------
# Neighbour list (engine/neighbours.py)
# ---------------------------------------------------------------------------

#: Verlet list, ghosts and the stage pair arrays, kept between stages:
#:   x_build (d, n), h_build (n,), skin (1,)   positions, lengths at the build; skin
#:   cand (2, n_cand)      candidate pairs (i, j); j is a ghost index for wall pairs
#:   bounds (5,)           class c of the candidates is cand[:, bounds[c]:bounds[c+1]]
#:                         (classes SAME, WALL_SAME, WALL_OTHER, MIXED: neighbours.py)
#:   builds (1,)           how many times the list was built (0: never)
#:   g_src, g_walls, g_phase   ghosts: source particle, mirror walls (-1 padded), phase
#:   pi, pj, r, f, e, a    stage pair arrays: i, j, r_ij, F_ij, e_ij (d, .), A_ij (d, .)
#:   g_omega, g_rho, g_p, g_c, g_h, g_x, g_u, g_v0, g_active
#:                         ghost state per stage (physics/walls.py update_ghosts)
NeighbourList = namedtuple("NeighbourList", [
    "x_build", "h_build", "skin", "cand", "bounds", "builds", "g_src", "g_walls", "g_phase",
    "pi", "pj", "r", "f", "e", "a",
    "g_omega", "g_rho", "g_p", "g_c", "g_h", "g_x", "g_u", "g_v0", "g_active"])


def empty_neighbour_list(d, n):
    """A neighbour list that forces a build at the first stage."""
    i8, f8 = np.int64, np.float64
    return NeighbourList(
        np.zeros((d, n)), np.zeros(n), np.zeros(1), np.zeros((2, 0), i8), np.zeros(5, i8),
        np.zeros(1, i8), np.zeros(0, i8), np.zeros((0, 3), i8), np.zeros(0, i8),
        np.zeros(0, i8), np.zeros(0, i8), np.zeros(0, f8), np.zeros(0, f8),
        np.zeros((d, 0)), np.zeros((d, 0)),
        np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0),
        np.zeros((d, 0)), np.zeros((d, 0)), np.zeros((d, 0)), np.zeros(0, np.int8))


# ---------------------------------------------------------------------------
# Work arrays: the base ones, then every effect's (physics/effects.py)
# ---------------------------------------------------------------------------

#: Work arrays every effect set has: primitives; RK stage derivatives and
#: state; the diagnostics column of one step and the probe denominators
#: (partial sums under MPI); kernel sums, position divergences and the
#: near-wall/interface marks, the minimum kernel sum ``fillmin`` (1,), that of the
#: particles away from walls and the interface ``fillbulk`` (1,) and the
#: void-flagged count ``void_count`` (1,) (physics/shifting.py kernel_sums); the
#: largest speed per phase (shifting's U_k, given by the driver under MPI);
#: per-thread derivative rows of the threaded same-phase loop
#: (engine/threads.py); ``order``: the initial index of the particle in each
#: row (the stepper stores particles in cell order, engine/neighbours.py
#: cell_order; output puts them back).
_BASE_ARRAYS = ("rho", "u", "p", "c", "h", "ks", "ystage", "col", "pden", "fill", "divr",
                "near", "fillmin", "fillbulk", "void_count", "umax", "tbuf", "order")
_EFFECT_ARRAYS = tuple((e.name, a) for e in EFFECTS for a in e.arrays)

Workspace = namedtuple("Workspace", list(_BASE_ARRAYS) + [a.name for _, a in _EFFECT_ARRAYS])


def workspace(d, n, n_stages, n_col, n_phase, n_probe, effects, n_threads, prim=None,
              partial_probes=False):
    """The work arrays for n particles of dimension d with the active
    ``effects`` (names); ``prim``: (rho, u, p, c, h) to use instead of new
    arrays. ``partial_probes``: record probe numerators and denominators
    (decomposed runs) instead of the Shepard ratios."""
    lay = StateLayout(d)
    nr = lay.n_rows
    if prim is None:
        prim = (np.empty(n), np.empty((d, n)), np.empty(n), np.empty(n), np.empty(n))
    nt = n_threads if n_threads > 1 else 0
    base = prim + (np.empty((n_stages, nr, n)), np.empty((nr, n)), np.empty(max(n_col, 0)),
                   np.zeros(n_probe if partial_probes else 0), np.empty(n), np.empty(n),
                   np.zeros(n, np.int8), np.full(1, np.nan), np.full(1, np.nan),
                   np.full(1, np.nan), np.zeros(n_phase), np.zeros((nt, nr, n)),
                   np.arange(n, dtype=np.int64))
    active = set(effects)
    extra = []
    for name, arr in _EFFECT_ARRAYS:
        shape = arr.shape(d, n, n_threads)
        if name not in active:
            shape = (0,) * len(shape)
        if arr.fill is None:
            extra.append(np.empty(shape, dtype=arr.dtype))
        else:
            extra.append(np.full(shape, arr.fill, dtype=arr.dtype))
    return Workspace(*(base + tuple(extra)))


# ---------------------------------------------------------------------------
# Control block of the stepper (engine/stepper.py)
# ---------------------------------------------------------------------------

#: One-element arrays, read and written by the compiled stepper and its driver:
#:   t, dt                 time and the current step
#:   t_end, t_stop, dt_min end of the run, where this call stops, collapse limit
#:   step                  steps done (column of the diagnostics buffer)
#:   stage, at             RK stage and the point of the step the stepper is at
#:                         (resumable: it returns to the driver at sync points)
#:   status, bad           failure code (engine/diagnostics.py) and particle
#:   pairs                 interacting pairs at the last stage
#:   n_own                 particles [0, n_own) are owned (the rest: MPI halo)
#:   sync                  1: return at the sync points (decomposed runs)
#:   budget                at most this many steps per call (the driver keeps
#:                         each call short, so that Ctrl-C is answered quickly)
Control = namedtuple("Control", ["t", "dt", "t_end", "t_stop", "dt_min", "step", "stage", "at",
                                 "status", "bad", "pairs", "n_own", "sync", "budget"])


def control(t_end, n_own, sync=False):
    f = lambda v: np.full(1, v, np.float64)      # noqa: E731
    i = lambda v: np.full(1, v, np.int64)        # noqa: E731
    return Control(f(0.0), f(0.0), f(t_end), f(0.0), f(0.0), i(0), i(0), i(0), i(0), i(-1),
                   i(0), i(n_own), i(int(sync)), i(2**62))
