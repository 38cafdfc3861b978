"""A spring-mounted wall: a rigid wall on a spring and a damper, moved by the
fluid (docs/METHOD.md §3.7; its reference, the spring-wall piston model, §5.5).

The wall slides along its inward normal n (displacement s > 0: into the
fluid, as a moving wall's, physics/wall_motion.py). Per unit wall area, with
mass m (kg/m^2), stiffness k (Pa/m), damping c (Pa s/m) and the pressure
p_back behind it (its rest load taken by the spring's preload)::

    m s'' = p_back - P - k s - c s',     P = -F.n / A_w

where F is the force the fluid's wall pairs put on the wall, the reaction to
the momentum they give the fluid (the contact pressure p* of each pair,
physics/fluxes.py contact_loop; for a corner ghost mirrored in several walls
its whole pair force is summed and only the normal component acts) and A_w
the wall's area (the domain's extent across n: 1 in 1D, a length per unit
depth in 2D). The wall's state, per unit area,

    s, w = s', D (the damper's dissipation, D' = c w^2), W (the fluid's work
    on the wall, W' = -P w)

is a small packed array ``y`` (4, 1) integrated by the same Runge-Kutta
stages as the particles (engine/rk.py stage_state and rk_update on it), so
the wall and the fluid are coupled at every stage. Its mechanical energy
E_w = m w^2/2 + k s^2/2 - p_back s obeys dE_w/dt = W' - D' exactly, which the
recorded W and D check; the fluid loses what the wall gains (W), and its
own Riemann dissipation.

At each stage the wall table is the rest table with this wall displaced
(:func:`walls_with_spring`); the ghosts mirror across it and carry its
velocity (physics/walls.py), probes on it move with it.
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from sphimpact.physics.kernels import SUPPORT
from sphimpact.physics.wall_motion import axis_wall, probes_on_wall
from sphimpact.physics.walls import WALL_NORMAL, WALL_POINT, WALL_VELOCITY

#: Rows of the wall state ``y``: displacement, velocity, damper dissipation,
#: work of the fluid on the wall (per unit wall area).
S, W, DISS, WORK = range(4)
N_STATE = 4
#: Entries of ``coef``: mass per area, stiffness, damping, back pressure, wall area.
MASS, STIFF, DAMP, PBACK, AREA = range(5)

#: The spring-mounted wall of a run, for the compiled stepper: ``row`` (1,) its
#: row in the wall table (empty: none), ``coef`` (5,) as above, ``y`` (4, 1)
#: its state at the step start, ``ks`` (n_stages, 4, 1) the stage derivatives,
#: ``ystage`` (4, 1) the stage state, ``force`` (d,) the fluid's force on it at
#: the last stage, ``pressure`` (1,) P at the last stage; ``walls_now`` the
#: wall table of the stage state, ``walls_build`` at the last Verlet build;
#: ``probe_on`` (n_probe,) 1 for a probe on this wall, ``probes_now`` the
#: probe points now.
SpringWall = namedtuple("SpringWall", ["row", "coef", "y", "ks", "ystage", "force", "pressure",
                                       "walls_now", "walls_build", "probe_on", "probes_now"])


def spring_block(walls, probes, n_stages, row=None, mass=1.0, stiffness=0.0, damping=0.0,
                 p_back=0.0, area=1.0):
    """The :data:`SpringWall` of wall ``row`` of the wall table ``walls``
    (``probes``: (n_probe, d) points; one on that wall's plane moves with
    it). ``row`` None: no spring-mounted wall (empty block)."""
    d = probes.shape[1]
    nw = walls.shape[0]
    on = probes_on_wall(walls, probes, row) if row is not None else np.zeros(probes.shape[0],
                                                                              np.int64)
    ns = n_stages if row is not None else 0
    return SpringWall(np.array([] if row is None else [row], np.int64),
                      np.array([mass, stiffness, damping, p_back, area], dtype=float),
                      np.zeros((N_STATE, 1)), np.zeros((ns, N_STATE, 1)), np.zeros((N_STATE, 1)),
                      np.zeros(d), np.full(1, np.nan), np.array(walls, dtype=float).reshape(nw, 3, d),
                      np.array(walls, dtype=float).reshape(nw, 3, d), on,
                      np.array(probes, dtype=float))


def engine_spring(scene, setup, active, walls, probes, n_stages, lo, hi):
    """(SpringWall, lo, hi) of a scene for the engine: the block (empty
    without the effect) and the domain box widened outward behind the wall
    by the domain's extent along its normal (how far it recedes is not known
    before the run; a particle following it must not be taken as escaping)."""
    from sphimpact.physics.effects import key_value
    lo = np.array(lo, dtype=float)
    hi = np.array(hi, dtype=float)
    if not active:
        return spring_block(walls, probes, n_stages), lo, hi
    row, axis = axis_wall(setup, key_value(scene, "wall.name"), "wall.name")
    n = np.asarray(walls[row, WALL_NORMAL])
    extent = hi - lo
    area = float(np.prod(np.delete(extent, axis)))     # 1 in 1D
    p_back = float(key_value(scene, "wall.back_pressure"))
    if not np.isfinite(p_back):
        p_back = float(setup.p0)                        # default: the scene's p0
    lo -= extent[axis] * np.maximum(n, 0.0)
    hi += extent[axis] * np.maximum(-n, 0.0)
    block = spring_block(walls, probes, n_stages, row, float(key_value(scene, "wall.mass")),
                         float(key_value(scene, "wall.stiffness")),
                         float(key_value(scene, "wall.damping")), p_back, area)
    return block, lo, hi


# ---------------------------------------------------------------------------
# compiled pieces (engine/stepper.py)
# ---------------------------------------------------------------------------

@njit(cache=True)
def walls_with_spring(sp, walls_in, ys):
    """The wall table ``walls_in`` with the spring wall at the state ys (4, 1)
    into sp.walls_now; returns the wall's displacement since the last Verlet
    build (engine/neighbours.py verlet_check)."""
    d = walls_in.shape[2]
    wn = sp.walls_now
    wn[:] = walls_in
    w = sp.row[0]
    dd = 0.0
    for a in range(d):
        nrm = walls_in[w, WALL_NORMAL, a]
        wn[w, WALL_POINT, a] += ys[S, 0] * nrm
        wn[w, WALL_VELOCITY, a] += ys[W, 0] * nrm
        dd += (wn[w, WALL_POINT, a] - sp.walls_build[w, WALL_POINT, a]) ** 2
    return np.sqrt(dd)


@njit(cache=True)
def spring_derivative(sp, walls_in, ys, out):
    """d/dt of the wall state ys (4, 1) into out (4, 1), under the force
    sp.force the fluid's wall pairs have just put on it (module docstring)."""
    d = walls_in.shape[2]
    w = sp.row[0]
    fn = 0.0
    for a in range(d):
        fn += sp.force[a] * walls_in[w, WALL_NORMAL, a]
    cf = sp.coef
    pf = -fn / cf[AREA]             # the fluid's pressure on the wall
    sp.pressure[0] = pf
    s = ys[S, 0]
    v = ys[W, 0]
    out[S, 0] = v
    out[W, 0] = (cf[PBACK] - pf - cf[STIFF] * s - cf[DAMP] * v) / cf[MASS]
    out[DISS, 0] = cf[DAMP] * v * v
    out[WORK, 0] = -pf * v


@njit(cache=True)
def probes_with_spring(sp, probes_in, walls_in):
    """The probe points ``probes_in`` with those on the spring wall moved with
    it (to sp.walls_now) into sp.probes_now."""
    d = probes_in.shape[1]
    w = sp.row[0]
    sp.probes_now[:] = probes_in
    for r in range(probes_in.shape[0]):
        if sp.probe_on[r] == 0:
            continue
        for a in range(d):
            sp.probes_now[r, a] += sp.walls_now[w, WALL_POINT, a] - walls_in[w, WALL_POINT, a]


@njit(cache=True)
def record_spring(sp, col, k):
    """The effect's diagnostics columns (physics/effects.py) into col[k:k+5]:
    displacement, velocity, the fluid's pressure on the wall, damper
    dissipation and the fluid's work on the wall (per unit area), of the
    step's end state (the pressure: of the last stage evaluated)."""
    col[k] = sp.y[S, 0]
    col[k + 1] = sp.y[W, 0]
    col[k + 2] = sp.pressure[0]
    col[k + 3] = sp.y[DISS, 0]
    col[k + 4] = sp.y[WORK, 0]


def wall_energy(wall: dict, p0: float, s, w):
    """Mechanical energy of the wall per unit area, m w^2/2 + k s^2/2 - p_back s
    (numpy), for a scene's ``[wall]`` table (p_back: its back_pressure, else
    the scene's p0)."""
    m, k = wall["mass"], wall["stiffness"]
    pb = wall.get("back_pressure", p0)
    s = np.asarray(s, dtype=float)
    w = np.asarray(w, dtype=float)
    return 0.5 * m * w * w + 0.5 * k * s * s - pb * s


@njit(cache=True)
def spring_time_step(dt, sp, walls_in, x, rho, c, h, n):
    """The effect's time-step limit: dt <= m / max(rho c) over the particles
    within a kernel support of the wall (the contact pressure's stiffness in
    the wall velocity, dP/dw = rho c, is a decay rate rho c / m of the wall's
    motion: RK4's real-axis limit is 2.78 / rate), and dt <= 0.5 sqrt(m / k)
    (>= 12 steps per period of the wall on its spring)."""
    w = sp.row[0]
    cf = sp.coef
    d = x.shape[0]
    zmax = 0.0
    for i in range(n):
        dist = 0.0
        for a in range(d):
            dist += (x[a, i] - sp.walls_now[w, WALL_POINT, a]) * walls_in[w, WALL_NORMAL, a]
        if dist < SUPPORT * h[i]:
            z = rho[i] * c[i]
            if z > zmax:
                zmax = z
    if zmax > 0.0:
        dt = min(dt, cf[MASS] / zmax)
    if cf[STIFF] > 0.0:
        dt = min(dt, 0.5 * np.sqrt(cf[MASS] / cf[STIFF]))
    return dt
