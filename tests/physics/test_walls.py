"""Tests of sphimpact.walls.with_ghosts (mirror particles, docs/METHOD.md §3.2).

Independent references: the reflection through a plane written here as a
Householder matrix R = I - 2 n n^T applied to x - p_w (and to u - u_w), the
point reflection of two orthogonal walls, the hydrostatic extrapolation
p_g = p_i + rho_i g.(x_g - x_i) with a numpy EOS, and the ghost criterion
(distance to the wall < 2 h_max).

Tolerances: mirrors are a handful of multiply-adds on O(1) numbers: 1e-14
absolute on positions/velocities of O(1); 1e-12 relative on pressures and
densities from the EOS (one power law, condition number gamma).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from sphimpact.physics.eos import phase_table
from sphimpact.physics.walls import with_ghosts

GAS = dict(rho0=1.2, c0=343.0, gamma=1.4, p_ref=1.2 * 343.0**2 / 1.4)
LIQ = dict(rho0=1000.0, c0=1500.0, gamma=7.0, p_ref=GAS["p_ref"])
EOS = phase_table([GAS, LIQ])


def _eos_p(rho, ph):
    e = (GAS, LIQ)[ph]
    k = e["rho0"] * e["c0"] ** 2 / e["gamma"]
    return e["p_ref"] + k * ((rho / e["rho0"]) ** e["gamma"] - 1.0)


def _eos_rho(p, ph):
    e = (GAS, LIQ)[ph]
    k = e["rho0"] * e["c0"] ** 2 / e["gamma"]
    return e["rho0"] * ((p - e["p_ref"]) / k + 1.0) ** (1.0 / e["gamma"])


def _eos_c(rho, ph):
    e = (GAS, LIQ)[ph]
    return e["c0"] * (rho / e["rho0"]) ** ((e["gamma"] - 1.0) / 2.0)


def _state(x, rng, h=None):
    d, n = x.shape
    u = rng.uniform(-3, 3, (d, n))
    v0 = u + rng.uniform(-0.5, 0.5, (d, n))     # distinct transport velocity
    omega = rng.uniform(0.5, 1.5, n) * 0.01 ** d
    phase = rng.integers(0, 2, n).astype(np.int64)
    rho = np.array([(GAS, LIQ)[k]["rho0"] for k in phase]) * rng.uniform(0.99, 1.01, n)
    m = rho * omega
    p = np.array([_eos_p(r, k) for r, k in zip(rho, phase)])
    c = np.array([_eos_c(r, k) for r, k in zip(rho, phase)])
    if h is None:
        h = rng.uniform(0.015, 0.03, n)
    return [np.ascontiguousarray(a) for a in (x, v0, u, omega, m, rho, p, c, h)] + [phase]


def _call(st, walls, gvec):
    x, v0, u, omega, m, rho, p, c, h, phase = st
    return with_ghosts(x, v0, u, omega, m, rho, p, c, h, phase, EOS,
                       np.ascontiguousarray(walls, dtype=float), np.asarray(gvec, float))


def _reflect(vec, point, normal):
    n = normal / np.linalg.norm(normal)
    r = np.eye(len(n)) - 2.0 * np.outer(n, n)
    return point + r @ (vec - point)


def test_1d_own_mirror_and_velocity():
    rng = np.random.default_rng(0)
    x = np.array([[0.003, 0.02, 0.05, 0.2]])
    st = _state(x, rng, h=np.full(4, 0.02))
    uw = 0.7
    walls = np.array([[[0.0], [1.0], [uw]]])
    xe, v0e, ue, omegae, me, rhoe, pe, ce, he, phasee, src = _call(st, walls, [0.0])
    n = 4
    # ghosts for x < 2 h_max = 0.04 only, in source order
    assert src.tolist() == [0, 1]
    for g, i in enumerate(src):
        k = n + g
        assert xe[0, k] == -x[0, i]                         # own mirror at -x
        assert ue[0, k] == pytest.approx(2 * uw - st[2][0, i], abs=1e-14)
        assert v0e[0, k] == pytest.approx(2 * uw - st[1][0, i], abs=1e-14)
        for arr, ref in ((omegae, st[3]), (me, st[4]), (rhoe, st[5]), (pe, st[6]),
                         (ce, st[7]), (he, st[8]), (phasee, st[9])):
            assert arr[k] == ref[i]
    # fluid part copied unchanged
    assert np.array_equal(xe[:, :n], x) and np.array_equal(ue[:, :n], st[2])
    assert np.array_equal(pe[:n], st[6]) and np.array_equal(phasee[:n], st[9])
    # relative normal velocity reversed: (u_g - u_w) = -(u_i - u_w)
    assert np.allclose(ue[0, n:] - uw, -(st[2][0, src] - uw), atol=1e-14)


def test_1d_tube_two_walls_no_corner_ghost():
    rng = np.random.default_rng(1)
    top = 0.1
    x = np.array([[0.01, 0.05, 0.09]])
    st = _state(x, rng, h=np.full(3, 0.05))        # cut 0.1: every particle near both walls
    walls = np.array([[[0.0], [1.0], [0.0]], [[top], [-1.0], [0.0]]])
    xe, *_, src = _call(st, walls, [0.0])
    # one ghost per (particle, wall), parallel walls give no "corner" ghost
    assert sorted(src.tolist()) == [0, 0, 1, 1, 2, 2]
    got = sorted(xe[0, 3:].tolist())
    ref = sorted([-0.01, -0.05, -0.09, 2 * top - 0.01, 2 * top - 0.05, 2 * top - 0.09])
    assert np.allclose(got, ref, atol=1e-15)


def test_2d_oblique_wall_mirror():
    rng = np.random.default_rng(2)
    n = 200
    pw = np.array([0.3, -0.2])
    nrm = np.array([math.cos(0.7), math.sin(0.7)])
    uw = np.array([0.4, -1.1])
    # points on the fluid side, 0 .. 0.1 from the plane
    t = rng.uniform(-0.5, 0.5, n)
    dist = rng.uniform(0.0, 0.1, n)
    tang = np.array([-nrm[1], nrm[0]])
    x = pw[:, None] + tang[:, None] * t + nrm[:, None] * dist
    st = _state(x, rng, h=np.full(n, 0.02))
    walls = np.array([[pw, nrm, uw]])
    xe, v0e, ue, *_, src = _call(st, walls, [0.0, 0.0])
    hmax = 0.02
    assert np.array_equal(src, np.nonzero(dist < 2 * hmax)[0])
    for g, i in enumerate(src):
        k = n + g
        assert np.allclose(xe[:, k], _reflect(x[:, i], pw, nrm), atol=1e-14)
        assert np.allclose(ue[:, k], _reflect(st[2][:, i], uw, nrm), atol=1e-14)
        assert np.allclose(v0e[:, k], _reflect(st[1][:, i], uw, nrm), atol=1e-14)
        # midpoint on the plane, segment along the normal
        mid = 0.5 * (xe[:, k] + x[:, i])
        assert abs((mid - pw) @ nrm) < 1e-15
        seg = xe[:, k] - x[:, i]
        assert abs(seg @ tang) < 1e-14
        # slip: tangential velocity kept, normal velocity relative to the wall reversed
        du_i = st[2][:, i] - uw
        du_g = ue[:, k] - uw
        assert du_g @ tang == pytest.approx(du_i @ tang, abs=1e-14)
        assert du_g @ nrm == pytest.approx(-(du_i @ nrm), abs=1e-14)


def test_2d_corner_ghosts_point_reflection():
    rng = np.random.default_rng(3)
    h = 0.02                         # ghost cut 2 h = 0.04
    pts = np.array([[0.01, 0.015],    # near both walls -> 3 ghosts
                    [0.01, 0.30],     # near x = 0 only
                    [0.30, 0.02],     # near y = 0 only
                    [0.30, 0.30]]).T  # none
    st = _state(pts, rng, h=np.full(4, h))
    walls = np.array([[[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]],
                      [[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]]])
    xe, v0e, ue, *_, src = _call(st, walls, [0.0, 0.0])
    n = 4
    assert sorted(src.tolist()) == [0, 0, 0, 1, 2]
    g0 = [n + g for g in range(src.shape[0]) if src[g] == 0]
    got = sorted(map(tuple, np.round(xe[:, g0].T, 15)))
    x0, y0 = pts[:, 0]
    assert got == sorted([(-x0, y0), (x0, -y0), (-x0, -y0)])
    corner = [k for k in g0 if xe[0, k] < 0 and xe[1, k] < 0][0]
    # corner ghost: point reflection through the corner, u -> -u
    assert np.allclose(xe[:, corner], -pts[:, 0], atol=1e-15)
    assert np.allclose(ue[:, corner], -st[2][:, 0], atol=1e-14)
    assert np.allclose(v0e[:, corner], -st[1][:, 0], atol=1e-14)


def test_hydrostatic_ghost_pressure():
    rng = np.random.default_rng(4)
    n = 60
    x = np.array([rng.uniform(0.0, 1.0, n), rng.uniform(0.0, 0.05, n)])
    st = _state(x, rng, h=np.full(n, 0.03))
    gvec = np.array([0.3, -9.81])
    walls = np.array([[[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]],       # floor
                      [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]])      # left wall
    xe, v0e, ue, omegae, me, rhoe, pe, ce, he, phasee, src = _call(st, walls, gvec)
    rho, p = st[5], st[6]
    assert src.shape[0] > n
    for g, i in enumerate(src):
        k = n + g
        pg = p[i] + rho[i] * gvec @ (xe[:, k] - x[:, i])
        ph = st[9][i]
        assert pe[k] == pytest.approx(pg, rel=1e-12)
        assert rhoe[k] == pytest.approx(_eos_rho(pg, ph), rel=1e-12)
        assert ce[k] == pytest.approx(_eos_c(rhoe[k], ph), rel=1e-12)
        assert me[k] == st[4][i] and omegae[k] == st[3][i] and phasee[k] == ph
    # floor ghosts (not corner ones) lie below their particle: higher pressure
    floor = [n + g for g, i in enumerate(src) if xe[1, n + g] < 0 and xe[0, n + g] > 0]
    assert all(pe[k] > p[src[k - n]] for k in floor)
    # without gravity the ghost keeps the particle's own state
    xe2, _, _, _, _, rhoe2, pe2, ce2, *_ , src2 = _call(st, walls, [0.0, 0.0])
    assert np.array_equal(src2, src)
    assert np.array_equal(pe2[n:], p[src]) and np.array_equal(rhoe2[n:], rho[src])
    assert np.array_equal(ce2[n:], st[7][src])


def test_no_ghost_beyond_two_hmax():
    rng = np.random.default_rng(5)
    h = np.array([0.01, 0.02, 0.015, 0.01, 0.01])     # h_max = 0.02 (particle 1)
    cut = 2 * 0.02
    x = np.array([[0.5 * cut, 0.9999 * cut, 1.0001 * cut, 1.5 * cut, 10 * cut]])
    st = _state(x, rng, h=h)
    walls = np.array([[[0.0], [1.0], [0.0]]])
    *_, src = _call(st, walls, [0.0])
    # the criterion uses the largest h of all particles, not the particle's own
    assert src.tolist() == [0, 1]
    # no wall at all: no ghost
    out = _call(st, np.zeros((0, 3, 1)), [0.0])
    assert out[-1].shape == (0,) and out[0].shape == (1, 5)


def test_3d_edge_ghosts():
    """3D, two orthogonal walls (an edge): 3 ghosts, the edge ghost being the
    reflection through the edge line (x, y) -> (-x, -y), z kept."""
    rng = np.random.default_rng(6)
    pts = np.array([[0.01], [0.012], [0.5]])
    st = _state(pts, rng, h=np.full(1, 0.02))
    walls = np.array([[[0.0, 0, 0], [1.0, 0, 0], [0.0, 0, 0]],
                      [[0.0, 0, 0], [0, 1.0, 0], [0.0, 0, 0]],
                      [[0.0, 0, 0], [0, 0, 1.0], [0.0, 0, 0]]])
    xe, *_, src = _call(st, walls, [0.0, 0.0, 0.0])
    got = sorted(map(tuple, np.round(xe[:, 1:].T, 15)))
    x0, y0, z0 = pts[:, 0]
    assert got == sorted([(-x0, y0, z0), (x0, -y0, z0), (-x0, -y0, z0)])


def test_3d_vertex_ghosts_point_reflection():
    rng = np.random.default_rng(7)
    pts = np.array([[0.01], [0.012], [0.008]])
    st = _state(pts, rng, h=np.full(1, 0.02))
    walls = np.array([[[0.0, 0, 0], [1.0, 0, 0], [0.0, 0, 0]],
                      [[0.0, 0, 0], [0, 1.0, 0], [0.0, 0, 0]],
                      [[0.0, 0, 0], [0, 0, 1.0], [0.0, 0, 0]]])
    xe, v0e, ue, *_, src = _call(st, walls, [0.0, 0.0, 0.0])
    got = sorted(map(tuple, np.round(xe[:, 1:].T, 15)))
    x0, y0, z0 = pts[:, 0]
    ref = sorted({(sx * x0, sy * y0, sz * z0) for sx in (1, -1) for sy in (1, -1)
                  for sz in (1, -1)} - {(x0, y0, z0)})
    assert got == ref            # 7 images, the vertex one (-x, -y, -z) included


def test_reflection_puts_particles_back_and_reverses_their_approach():
    """walls.reflect_at_walls: a particle carried behind a wall is mirrored
    back (specular reflection), its normal momentum relative to the wall
    reversed if it still points out; particles inside are untouched."""
    from sphimpact.physics.walls import reflect_at_walls
    walls = np.array([[[0.0, 0.0], [1.0, 0.0], [0.5, 0.0]],      # x = 0, moving at +0.5 m/s
                      [[0.0, 2.0], [0.0, -1.0], [0.0, 0.0]]])    # y = 2 (roof)
    x = np.array([[-0.01, 0.3, 0.4], [1.0, 2.02, 1.0]])
    m = np.array([2.0, 1.0, 1.0])
    q = np.array([[-1.0, 0.1, -3.0], [0.2, 0.5, 0.0]])          # velocities -0.5, .., -3
    x0, q0 = x.copy(), q.copy()
    n = reflect_at_walls(x, m, q, 3, walls)
    assert n == 2
    assert x[0, 0] == pytest.approx(0.01) and x[1, 0] == 1.0
    # relative normal momentum (q - m u_w).n = -1 - 1 = -2 -> +2: q = 2 + m u_w = 3
    assert q[0, 0] == pytest.approx(3.0) and q[1, 0] == 0.2
    assert x[1, 1] == pytest.approx(1.98) and q[1, 1] == pytest.approx(-0.5)
    assert np.array_equal(x[:, 2], x0[:, 2]) and np.array_equal(q[:, 2], q0[:, 2])


def test_standoff_slows_the_approach_and_nothing_else():
    """wall_standoff (docs/METHOD.md §3.2): within f dx of a moving oblique
    wall the approaching normal part of v0 - u_w is scaled by delta/(f dx);
    tangential parts, receding particles and particles beyond f dx are
    untouched; a particle behind the plane gets the wall's normal velocity.
    Integrating dx/dt = v0 (a fluid velocity toward the wall held fixed), a
    particle slows as exp(-|u_n| t / (f dx)) and never reaches the plane."""
    from sphimpact.physics.walls import wall_standoff
    nrm = np.array([0.6, 0.8])
    uw = np.array([0.3, -0.2])
    walls = np.ascontiguousarray([[[0.0, 0.0], nrm, uw]], dtype=float)
    t = np.array([-0.8, 0.6])                       # tangent
    dx, f = 0.1, 0.5
    ds = f * dx
    deltas = np.array([0.3 * ds, 0.8 * ds, 1.2 * ds, 0.5 * ds, -0.2 * ds])
    vrel_n = np.array([-2.0, -1.0, -2.0, +1.5, -1.0])
    x = np.ascontiguousarray((deltas[:, None] * nrm + 0.7 * t).T)
    v0 = np.ascontiguousarray((uw + vrel_n[:, None] * nrm + 0.9 * t).T)
    omega = np.full(5, dx ** 2)
    out = v0.copy()
    wall_standoff(x, omega, walls, f, out)
    got_n = nrm @ (out - uw[:, None])
    want_n = np.array([-2.0 * 0.3, -1.0 * 0.8, -2.0, 1.5, 0.0])
    assert np.allclose(got_n, want_n, atol=1e-14)
    assert np.allclose(t @ out, t @ v0, atol=1e-14)
    # the approach, integrated with small explicit steps: delta(t) = delta0 exp(-U t / ds)
    U, h = 2.0, 1e-4
    xp = np.ascontiguousarray((0.9 * ds * nrm)[:, None])
    walls0 = np.ascontiguousarray([[[0.0, 0.0], nrm, [0.0, 0.0]]], dtype=float)
    for _ in range(2000):                           # 0.2 s: 8 e-folds
        vp = np.ascontiguousarray((-U * nrm)[:, None])
        wall_standoff(xp, np.full(1, dx ** 2), walls0, f, vp)
        xp += h * vp
    # explicit Euler of d' = -U d / ds: (1 - U h / ds)^2000, 1 % of the exact exponential
    assert float(nrm @ xp[:, 0]) == pytest.approx(0.9 * ds * (1 - U * h / ds) ** 2000,
                                                  rel=1e-9)
    assert float(nrm @ xp[:, 0]) > 0.0
