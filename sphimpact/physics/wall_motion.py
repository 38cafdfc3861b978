"""Moving walls: a wall whose position follows a prescribed motion
(docs/METHOD.md §3.5).

A moving wall slides along its inward normal n: its point is p_w(t) = p_w0 +
s(t) n and its velocity u_w(t) = s'(t) n (s > 0: into the fluid). Its mirror
ghosts (physics/walls.py) then carry the wall velocity, u_g = u_i - 2((u_i -
u_w).n) n, so the wall flux's contact state moves with the wall: u*.n =
u_w.n, p* = p_i + rho_i c_i (u_i - u_w).(-n) (§3.2).

Every law is stored as a piecewise cubic Hermite curve: knots (t_k, s_k,
s'_k), cubic between knots (exact for a constant velocity and for a linear
velocity ramp; the sinusoid is sampled with its exact derivative, 512 knots
per period, error < 1e-9 of the amplitude; a table of (t, s) gets PCHIP
slopes, Fritsch & Carlson 1980, shape-preserving, via scipy). Before the
first knot the wall is at rest at s_0; after the last at rest at s_last,
unless the law is periodic (the sinusoid), then it repeats.

The scene keys live in the ``wall_motion`` effect (physics/effects.py); this
module turns them into the knots (:func:`motion_knots`, Python) and
evaluates them in the compiled stepper (:func:`motion_at`, :func:`walls_at`).
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from sphimpact.physics.walls import WALL_NORMAL, WALL_POINT, WALL_VELOCITY

#: Knots per period of the sinusoid law.
SINE_KNOTS = 512

#: The moving walls of a run, for the compiled stepper: ``moving[k]`` is the
#: row in the wall table of moving wall k; its knots are ``knots_t[k, :n]``,
#: ``knots_s``, ``knots_v`` (n = n_knots[k]); ``period[k]`` > 0 repeats them.
#: ``walls_now`` is the wall table at the current stage time, ``walls_build``
#: at the last Verlet build; ``probe_wall[r]`` the moving wall probe r sits on
#: (-1: none), ``probes_now`` the probe points now.
WallMotion = namedtuple("WallMotion", ["moving", "knots_t", "knots_s", "knots_v", "n_knots",
                                       "period", "walls_now", "walls_build", "probe_wall",
                                       "probes_now"])


# ---------------------------------------------------------------------------
# laws -> knots (Python side)
# ---------------------------------------------------------------------------

def motion_knots(keys: dict, t_end: float):
    """(t, s, v, period) of the law in the ``wall_motion`` table ``keys``
    (law, velocity, ramp_time, amplitude, period, start, times,
    displacements) up to the run's end t_end."""
    law = keys["law"]
    t0 = float(keys.get("start", 0.0))
    far = t0 + 2.0 * max(t_end, 1.0) + float(keys.get("ramp_time", 0.0))   # past the run's end
    if law == "constant":
        V = float(keys["velocity"])
        return (np.array([t0, far]), np.array([0.0, V * (far - t0)]), np.array([V, V]), 0.0)
    if law == "ramp":
        V = float(keys["velocity"])
        tr = float(keys["ramp_time"])
        # the velocity rises linearly from 0 to V over tr: s = V t^2 / (2 tr), then V t - V tr/2
        return (np.array([t0, t0 + tr, far]),
                np.array([0.0, 0.5 * V * tr, V * (far - t0 - 0.5 * tr)]),
                np.array([0.0, V, V]), 0.0)
    if law == "sinusoid":
        A = float(keys["amplitude"])
        T = float(keys["period"])
        om = 2.0 * np.pi / T
        tk = t0 + np.linspace(0.0, T, SINE_KNOTS + 1)
        return tk, A * np.sin(om * (tk - t0)), A * om * np.cos(om * (tk - t0)), T
    if law == "table":
        from scipy.interpolate import PchipInterpolator
        t = np.asarray(keys["times"], dtype=float)
        s = np.asarray(keys["displacements"], dtype=float)
        if t.size == 2:      # (PCHIP needs 2 points: a straight segment)
            v = np.full(2, (s[1] - s[0]) / (t[1] - t[0]))
        else:
            v = PchipInterpolator(t, s).derivative()(t)
        return t, s, v, 0.0
    raise ValueError(f"no motion for law {law!r}")


def displacement(knots, tau):
    """s(tau), s'(tau) of the knots (t, s, v, period) at the times tau
    (numpy; the same curve as :func:`motion_at`)."""
    from scipy.interpolate import CubicHermiteSpline
    t, s, v, period = knots
    tau = np.asarray(tau, dtype=float)
    if period > 0.0:
        tau = np.where(tau >= t[0], t[0] + np.mod(tau - t[0], period), tau)
    spl = CubicHermiteSpline(t, s, v)
    inside = (tau >= t[0]) & (tau <= t[-1])
    pos = np.where(tau < t[0], s[0], np.where(tau > t[-1], s[-1], spl(np.clip(tau, t[0], t[-1]))))
    vel = np.where(inside, spl.derivative()(np.clip(tau, t[0], t[-1])), 0.0)
    return pos, vel


def scene_knots(scene):
    """The knots (t, s, v, period) of a scene's wall motion."""
    return motion_knots(dict(scene.data.get("wall_motion", {})),
                        float(scene.data["numerics"]["t_end"]))


def engine_motion(scene, setup, active, walls, probes, lo, hi):
    """(WallMotion, lo, hi) of a scene for the engine: the moving wall's
    block (empty without the effect) and the domain box widened by the
    farthest the wall moves out of it (a particle following it must not be
    taken as escaping)."""
    lo = np.array(lo, dtype=float)
    hi = np.array(hi, dtype=float)
    if not active:
        return wall_motion_block(walls, probes, None, None), lo, hi
    row = moving_row(scene, setup)
    knots = scene_knots(scene)
    t_end = float(scene.data["numerics"]["t_end"])
    tau = np.union1d(np.linspace(0.0, t_end, 4001), knots[0][knots[0] <= t_end])
    s, _ = displacement(knots, tau)
    out = max(0.0, -float(s.min())) * 1.01     # (1 %: the curve between the samples)
    n = walls[row, WALL_NORMAL]
    lo -= out * np.maximum(n, 0.0)
    hi += out * np.maximum(-n, 0.0)
    return wall_motion_block(walls, probes, row, knots), lo, hi


def moving_row(scene, setup) -> int:
    """Row of the moving wall in the setup's wall table (its normal must be
    along an axis: the domain measure of the void fraction follows it)."""
    return axis_wall(setup, scene.data["wall_motion"]["wall"], "wall_motion.wall")[0]


def axis_wall(setup, name: str, field: str):
    """(row, axis) of wall ``name`` of a setup, which must be normal to an axis
    to move (a moving or spring-mounted wall); otherwise an input error on
    ``field``."""
    from sphimpact.errors import InputError
    row = list(setup.wall_names).index(name)
    n = np.asarray(setup.walls[row, WALL_NORMAL])
    if np.count_nonzero(np.abs(n) > 1e-12) != 1:
        raise InputError(field, f"wall {name!r} is not normal to an axis; only "
                                "axis-aligned walls can move")
    return row, int(np.argmax(np.abs(n)))


def displaced_measure(setup, axis: int, s):
    """The domain's length/area/volume with the wall normal to ``axis``
    displaced by s (along its inward normal: s > 0 shrinks the domain)."""
    extent = float(setup.domain_hi[axis] - setup.domain_lo[axis])
    return setup.domain_measure * (extent - np.asarray(s, dtype=float)) / extent


def probes_on_wall(walls, probes, row):
    """(n_probe,) 1 for a probe on the plane of wall ``row``, else 0."""
    n = walls[row, WALL_NORMAL]
    on = np.zeros(probes.shape[0], np.int64)
    for r in range(probes.shape[0]):
        dist = float(np.dot(probes[r] - walls[row, WALL_POINT], n))
        if abs(dist) <= 1e-9 * (1.0 + float(np.abs(probes[r]).max())):
            on[r] = 1
    return on


def domain_measure(scene, setup, times):
    """The fluid domain's length/area/volume at ``times`` (the box
    [domain_lo, domain_hi] with the moving wall displaced): the reference of
    the void fraction."""
    times = np.asarray(times, dtype=float)
    if "wall_motion" not in scene.data or scene.data["wall_motion"].get("law", "none") == "none":
        return np.full(times.shape, setup.domain_measure)
    _, axis = axis_wall(setup, scene.data["wall_motion"]["wall"], "wall_motion.wall")
    s, _ = displacement(scene_knots(scene), times)
    return displaced_measure(setup, axis, s)


def wall_motion_block(walls, probes, moving_row, knots):
    """The :data:`WallMotion` of one moving wall (row ``moving_row`` of the
    wall table ``walls``; ``probes``: (n_probe, d) points, a probe on that
    wall's plane moves with it). ``moving_row`` None: no moving wall (empty)."""
    d = probes.shape[1]
    nw = walls.shape[0]
    if moving_row is None:
        z = np.zeros((0, 1))
        return WallMotion(np.zeros(0, np.int64), z, z.copy(), z.copy(), np.zeros(0, np.int64),
                          np.zeros(0), np.zeros((nw, 3, d)), np.zeros((nw, 3, d)),
                          np.full(probes.shape[0], -1, np.int64), np.array(probes, dtype=float))
    t, s, v, period = knots
    on = probes_on_wall(walls, probes, moving_row) - 1     # moving wall 0, or -1: none
    return WallMotion(np.array([moving_row], np.int64), t[None, :].copy(), s[None, :].copy(),
                      v[None, :].copy(), np.array([t.size], np.int64), np.array([period]),
                      np.array(walls, dtype=float), np.array(walls, dtype=float), on,
                      np.array(probes, dtype=float))


# ---------------------------------------------------------------------------
# compiled evaluation
# ---------------------------------------------------------------------------

@njit(cache=True)
def motion_at(kt, ks, kv, nk, period, tau):
    """(s, s') at time tau of the cubic Hermite curve with knots kt[:nk],
    ks, kv (at rest outside the knots; repeated with ``period`` > 0)."""
    if tau < kt[0]:
        return ks[0], 0.0
    if period > 0.0:
        tau = kt[0] + (tau - kt[0]) % period
    if tau > kt[nk - 1]:
        return ks[nk - 1], 0.0
    lo = 0
    hi = nk - 1
    while hi - lo > 1:          # kt[lo] <= tau <= kt[hi]
        mid = (lo + hi) // 2
        if kt[mid] <= tau:
            lo = mid
        else:
            hi = mid
    hk = kt[hi] - kt[lo]
    th = (tau - kt[lo]) / hk
    t2 = th * th
    t3 = t2 * th
    s = ((2.0 * t3 - 3.0 * t2 + 1.0) * ks[lo] + (t3 - 2.0 * t2 + th) * hk * kv[lo]
         + (-2.0 * t3 + 3.0 * t2) * ks[hi] + (t3 - t2) * hk * kv[hi])
    v = ((6.0 * t2 - 6.0 * th) / hk * (ks[lo] - ks[hi]) + (3.0 * t2 - 4.0 * th + 1.0) * kv[lo]
         + (3.0 * t2 - 2.0 * th) * kv[hi])
    return s, v


@njit(cache=True)
def walls_at(mo, walls0, tau):
    """The wall table at time tau into mo.walls_now: the rest table walls0
    with each moving wall displaced by s(tau) n and moving at s'(tau) n.
    Returns the largest |s(tau) - s(build)| of the moving walls (for the
    Verlet condition, engine/neighbours.py verlet_check)."""
    d = walls0.shape[2]
    wn = mo.walls_now
    wn[:] = walls0
    drift = 0.0
    for k in range(mo.moving.shape[0]):
        w = mo.moving[k]
        s, v = motion_at(mo.knots_t[k], mo.knots_s[k], mo.knots_v[k], mo.n_knots[k],
                         mo.period[k], tau)
        dd = 0.0
        for a in range(d):
            nrm = walls0[w, WALL_NORMAL, a]
            wn[w, WALL_POINT, a] += s * nrm
            wn[w, WALL_VELOCITY, a] += v * nrm
            dd += (wn[w, WALL_POINT, a] - mo.walls_build[w, WALL_POINT, a]) ** 2
        drift = max(drift, np.sqrt(dd))
    return drift


@njit(cache=True)
def record_motion(mo, tau, col, k):
    """The diagnostics columns of the effect (physics/effects.py): the moving
    wall's displacement and velocity at tau into col[k], col[k + 1]."""
    s, v = motion_at(mo.knots_t[0], mo.knots_s[0], mo.knots_v[0], mo.n_knots[0],
                     mo.period[0], tau)
    col[k] = s
    col[k + 1] = v


@njit(cache=True)
def probes_at(mo, probes0, walls0, tau):
    """The probe points at time tau into mo.probes_now (a probe on a moving
    wall moves with it)."""
    d = probes0.shape[1]
    mo.probes_now[:] = probes0
    for r in range(probes0.shape[0]):
        k = mo.probe_wall[r]
        if k < 0:
            continue
        s, _ = motion_at(mo.knots_t[k], mo.knots_s[k], mo.knots_v[k], mo.n_knots[k],
                         mo.period[k], tau)
        w = mo.moving[k]
        for a in range(d):
            mo.probes_now[r, a] += s * walls0[w, WALL_NORMAL, a]
