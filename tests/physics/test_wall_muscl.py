"""MUSCL states on the wall pairs (the wall_muscl effect, docs/METHOD.md §3.2):
the ghost's gradient is its source's mirrored, and a symmetry plane then sees
the flow as the full domain does.

References: (1) the ghosts' own fields (physics/walls.update_ghosts) for an
affine source field, whose gradients a least-squares fit recovers exactly;
(2) the full domain of a mirror-symmetric flow, of which the half domain with
a symmetry plane is a model."""
from __future__ import annotations

import numpy as np
import pytest

from sphimpact.cases.setup import densities
from sphimpact.config.scene import load_scene
from sphimpact.engine.assembly import evaluate_rhs
from sphimpact.engine.stepper import Switches
from sphimpact.physics.eos import eos_density, phase_table
from sphimpact.physics.fluxes import ACOUSTIC, same_phase_variant
from sphimpact.physics.walls import ghost_list, ghost_slopes, ghost_states, update_ghosts

from pair_states import ETA_H, GAS, LIQ, pack

TABLE = phase_table([LIQ])


def _walls(normals, points):
    """Wall table (n_wall, 3, d): point, inward unit normal, velocity 0."""
    out = []
    for p, n in zip(points, normals):
        n = np.asarray(n, float) / np.linalg.norm(n)
        out.append([p, n, np.zeros(len(n))])
    return np.array(out, float)


@pytest.mark.parametrize("normals", [((1, 0), (0, 1)), ((1, 0), (1, 1.7))],
                         ids=["orthogonal", "oblique"])
def test_ghost_slopes_are_the_mirrored_field(normals):
    """For an affine source field (p = p0 + a.x, u = u0 + G x, uniform density,
    gravity on) every ghost family (the same mirror walls) carries an affine
    field of the ghost positions; its gradient, fitted by least squares from the
    ghosts update_ghosts builds, equals ghost_slopes' mirrored gradient along a
    pair direction to round-off (1e-9 of the field's scale: the fit is exact for
    an affine field, its conditioning costs a few digits). With two walls the
    corner ghosts are mirrored twice; the oblique pair of walls (not
    commuting reflections) checks that M^T e and M t take the mirrors in
    opposite orders."""
    rng = np.random.default_rng(3)
    d = 2
    walls = _walls(normals, [(0.0, 0.0), (0.0, 0.0)])
    n = 12
    # sources in the wedge x.n_w > 0 of both walls, within 0.5 m of the corner
    x = np.empty((d, 0))
    while x.shape[1] < n:
        c = rng.uniform(0.0, 0.5, (d, 1))
        if all(float((c[:, 0]) @ walls[w, 1]) > 0.02 for w in range(2)):
            x = np.hstack([x, c])
    a = np.array([3.0e3, -2.0e3])
    G = np.array([[0.7, -1.3], [2.1, 0.4]])
    p = 1.0e5 + a @ x
    u = np.array([0.3, -0.2])[:, None] + G @ x
    rho = np.full(n, 1000.0)
    c = np.full(n, 300.0)
    omega = np.full(n, 0.01)
    h = np.full(n, 0.15)
    phase = np.zeros(n, np.int64)
    gvec = np.array([0.3, -9.81])
    src, gw = ghost_list(x, 10.0, walls)
    gs = ghost_states(src, gw, d)
    update_ghosts(x, u.copy(), u, omega, rho, p, c, h, phase, TABLE, walls, gvec, gs, 10.0)
    grad = np.zeros((n, 1 + d, d))
    grad[:, 0, :] = a
    grad[:, 1:, :] = G
    ee = np.array([[0.6], [-0.8]])
    sl, sg, wk = np.empty(1 + d), np.empty(1 + d), np.empty((2, d))
    families = {tuple(r) for r in gw}
    assert len(families) == 3           # mirrored in wall 0, in wall 1, in both
    for fam in families:
        qs = [q for q in range(len(src)) if tuple(gw[q]) == fam]
        xg = gs.g_x[:, qs]
        lhs = np.vstack([np.ones(len(qs)), xg]).T
        fit_p = np.linalg.lstsq(lhs, gs.g_p[qs], rcond=None)[0][1:]
        fit_u = np.array([np.linalg.lstsq(lhs, gs.g_u[b, qs], rcond=None)[0][1:]
                          for b in range(d)])
        for q in qs:
            ghost_slopes(0, 0, src[q], q, ee, grad, rho, gvec, gw, walls, sl, sg, wk)
            assert sl[0] == pytest.approx(a @ ee[:, 0], rel=1e-12)
            assert np.allclose(sl[1:], G @ ee[:, 0], rtol=1e-12)
            assert sg[0] == pytest.approx(fit_p @ ee[:, 0], rel=1e-9)
            assert np.allclose(sg[1:], fit_u @ ee[:, 0], rtol=1e-9, atol=1e-9)


def _symmetric_flow(seed):
    """A jittered lattice symmetric about x = 0 (16 columns of 0.1 m each side,
    18 rows), liquid, a smooth flow mirror-symmetric about the plane (u_x odd in
    x, u_y and p even). Returns (full state, full phase, the rows with x > 0)."""
    rng = np.random.default_rng(seed)
    dx = 0.1
    gx = (np.arange(16) + 0.5) * dx
    gy = (np.arange(18) + 0.5) * dx
    xr = np.array([a.ravel() for a in np.meshgrid(gx, gy, indexing="ij")])
    xr += 0.15 * dx * rng.uniform(-1, 1, xr.shape)
    xr[0] = np.maximum(xr[0], 0.2 * dx)
    xl = xr * np.array([[-1.0], [1.0]])
    x = np.hstack([xr, xl])
    xs, ys = x
    pr = LIQ["p_ref"] + 4.0e4 * (np.cos(2.0 * ys) + 0.5 * xs ** 2)
    rho = np.array([eos_density(v, LIQ["rho0"], LIQ["c0"], LIQ["gamma"], LIQ["p_ref"]) for v in pr])
    u = np.array([3.0 * np.sin(1.4 * xs) * (1.0 + 0.3 * ys), 2.0 * np.cos(1.4 * xs) + ys])
    omega = np.tile(dx * dx * rng.uniform(0.95, 1.05, xr.shape[1]), 2)
    y = pack(x, omega, rho * omega, u)
    phase = np.zeros(x.shape[1], np.int64)
    return y, phase, np.arange(xr.shape[1])


@pytest.mark.parametrize("ren", [False, True], ids=["plain", "renormalised"])
def test_symmetry_plane_sees_the_full_domain(ren):
    """The half domain x > 0 with a symmetry plane at x = 0 against the full
    domain of the mirror-symmetric flow, one RHS evaluation (MUSCL, van Leer):
    the momentum rate of the particles within 0.35 m of the plane (away from
    the lattice's other edges). First-order wall pairs carry the upwind term
    rho c |u_n| of the particles' own normal velocity (METHOD §8.5: half of
    the pocket's damping); with MUSCL states the wall pair reconstructs u_n to
    ~0 on the plane, as the full domain's pairs across it do. Measured: the
    largest error of dq_x, relative to the largest |dq_x| of the full domain
    there, falls from 4.4 (plain) and 3.6 (renormalised) to 1.0e-5 and 0.047;
    asserted: at least 10 times smaller (the rest, with renormalisation, is the
    mirror's A_ij, which MUSCL does not change)."""
    y, phase, right = _symmetric_flow(5)
    d = 2
    table = TABLE
    sw = dict(gravity=0, walls=1, interface=0, muscl=1, renormalization=int(ren),
              same_variant=same_phase_variant(True, 1, ACOUSTIC, False), riemann=ACOUSTIC)
    none = np.zeros((0, 3, d))
    full = evaluate_rhs(y, phase, table, none, np.zeros(d), ETA_H,
                        Switches(**{**sw, "walls": 0}))[0][:, right]
    plane = _walls([(1.0, 0.0)], [(0.0, 0.0)])
    yh = np.ascontiguousarray(y[:, right])
    ph = np.ascontiguousarray(phase[right])
    fo = evaluate_rhs(yh, ph, table, plane, np.zeros(d), ETA_H, Switches(**sw))[0]
    mu = evaluate_rhs(yh, ph, table, plane, np.zeros(d), ETA_H,
                      Switches(**sw, wall_muscl=1))[0]
    xs, ys = yh[0], yh[1]
    near = (xs < 0.35) & (ys > 0.45) & (ys < 1.35)
    qx = d + 2
    scale = np.abs(full[qx, near]).max()
    err_fo = np.abs(fo[qx, near] - full[qx, near]).max() / scale
    err_mu = np.abs(mu[qx, near] - full[qx, near]).max() / scale
    print(f"dq_x error near the plane: first order {err_fo:.3g}, MUSCL {err_mu:.3g}")
    assert err_mu < 0.1 * err_fo
    # only the wall pairs' momentum and volume terms change: the mass rates are bitwise equal
    assert np.array_equal(fo[d + 1], mu[d + 1])


def test_scene_key_records_the_effect():
    """numerics.wall_muscl switches the effect on (recorded in the run's
    effects) only where there are walls; off by default."""
    assert "wall_muscl" not in load_scene("gas_pocket_2d").implied_effects()
    on = load_scene("gas_pocket_2d", ["numerics.wall_muscl=true"])
    assert "wall_muscl" in on.implied_effects()
    off = load_scene("gas_pocket_2d", ["numerics.wall_muscl=true",
                                       "effects.disable=['wall_muscl']"])
    assert "wall_muscl" not in off.implied_effects()
    open_tube = load_scene("shock_tube_1d", ["numerics.wall_muscl=true", "geometry.walls=false"])
    assert "wall_muscl" not in open_tube.implied_effects()


def _one_particle_at_the_plane(un):
    """A liquid lattice whose nearest column is 2.8 dx from a plane at x = 0
    (inward normal +x) and one particle i at 0.3 dx from it, moving along the
    normal at un (< 0: towards the plane), in a smooth velocity field. Within
    one support (2h = 3 dx) i meets the lattice's first column, whose ghosts
    (5.6 dx and more from i) it does not meet: its only wall pair is its own
    mirror, and no other particle has a wall pair. Returns (y, phase, walls)."""
    rng = np.random.default_rng(11)
    dx = 0.1
    gx = (2.8 + np.arange(6)) * dx
    gy = np.arange(10) * dx
    x = np.array([a.ravel() for a in np.meshgrid(gx, gy, indexing="ij")])
    x += 0.05 * dx * rng.uniform(-1, 1, x.shape)
    x = np.hstack([x, [[0.3 * dx], [4.5 * dx]]])
    xs, ys = x
    u = np.array([0.4 * np.sin(3.0 * ys) + 0.2 * xs, 0.3 * np.cos(2.0 * xs)])
    u[:, -1] = (un, 0.1)
    pr = LIQ["p_ref"] + 2.0e4 * np.cos(2.0 * ys) + 1.0e4 * xs
    rho = np.array([eos_density(v, LIQ["rho0"], LIQ["c0"], LIQ["gamma"], LIQ["p_ref"])
                    for v in pr])
    omega = np.full(x.shape[1], dx * dx)
    return pack(x, omega, rho * omega, u), np.zeros(x.shape[1], np.int64), \
        _walls([(1.0, 0.0)], [(0.0, 0.0)])


@pytest.mark.parametrize("un", [-0.5, 0.5], ids=["approaching", "receding"])
def test_approach_rule_keeps_the_first_order_state_towards_the_own_mirror(un):
    """numerics.wall_approach_upwind (the phase table's WAPP column): with MUSCL
    wall pairs, a particle approaching its own mirror takes that pair's
    first-order acoustic state, p* = p + rho c |u_n| (the wall's impermeability,
    docs/METHOD.md §3.2), and any other wall pair keeps its MUSCL state. The
    particle's only wall pair here is its own mirror: approaching, its rates
    equal those of first-order wall pairs bit for bit (and push it off the wall
    harder than the MUSCL state does); receding, those of MUSCL wall pairs bit
    for bit. Every other particle's rates are the same in all three."""
    y, phase, plane = _one_particle_at_the_plane(un)
    d = 2
    sw = dict(gravity=0, walls=1, interface=0, muscl=1, renormalization=0,
              same_variant=same_phase_variant(True, 1, ACOUSTIC, False), riemann=ACOUSTIC)
    rates = {}
    for name, table, wm in (("first_order", TABLE, 0), ("muscl", TABLE, 1),
                            ("approach", phase_table([LIQ], wall_approach=True), 1)):
        rates[name] = evaluate_rhs(y, phase, table, plane, np.zeros(d), ETA_H,
                                   Switches(**sw, wall_muscl=wm))[0]
    i = y.shape[1] - 1
    rest = slice(0, i)
    assert np.array_equal(rates["approach"][:, rest], rates["muscl"][:, rest])
    assert np.array_equal(rates["approach"][:, rest], rates["first_order"][:, rest])
    same = "first_order" if un < 0 else "muscl"
    other = "muscl" if un < 0 else "first_order"
    assert np.array_equal(rates["approach"][:, i], rates[same][:, i])
    qx = d + 2
    assert rates["approach"][qx, i] != rates[other][qx, i]     # the rule acts on i alone
    if un < 0:
        # the upwind term rho c |u_n| = 1.5e5 Pa here: a larger push off the plane (+x)
        assert rates["approach"][qx, i] > rates["muscl"][qx, i]


def test_approach_rule_needs_wall_muscl_and_fills_the_table():
    from sphimpact.errors import InputError
    from sphimpact.physics.phase_table import WAPP
    with pytest.raises(InputError, match="numerics.wall_approach_upwind"):
        load_scene("dam_break_2d", ["numerics.wall_muscl=false"])
    sc = load_scene("dam_break_2d")
    setup = sc.case.build(sc)
    assert np.all(setup.eos[:, WAPP] == 1.0)
    off = load_scene("gas_pocket_2d", ["numerics.wall_muscl=true"])
    assert np.all(off.case.build(off).eos[:, WAPP] == 0.0)


def test_a_phase_can_keep_first_order_wall_pairs():
    """phases.<name>.wall_muscl = false (the phase table's WFO column): under
    wall_muscl that phase's wall pairs keep first-order states while the other
    phase's take MUSCL states. A liquid below and a gas above, both next to a
    symmetry plane, one RHS evaluation: with the gas first order at the wall,
    every gas particle's rates equal those of first-order wall pairs bit for
    bit and every liquid particle's those of MUSCL wall pairs bit for bit (the
    same-phase and interface pairs are the same in all three runs); both
    phases' wall particles do change between first-order and MUSCL walls, so
    each equality tests the switch."""
    y, phase, right = _symmetric_flow(7)
    d = 2
    y = np.ascontiguousarray(y[:, right])
    xs, ys = y[0], y[1]
    gas = ys > 0.9
    phase = gas.astype(np.int64)            # 0 liquid, 1 gas
    pr = LIQ["p_ref"] + 1.0e3 * np.cos(2.0 * ys) + 5.0e2 * xs
    both = phase_table([LIQ, GAS])
    y[d + 1] = densities(both, phase, pr) * y[d]      # mass = rho(p) omega, per phase's EOS
    y[d + 2:] = y[d + 1] * np.array([3.0 * np.sin(1.4 * xs), 2.0 * np.cos(1.4 * xs) + ys])
    plane = _walls([(1.0, 0.0)], [(0.0, 0.0)])
    sw = dict(gravity=0, walls=1, interface=1, muscl=1, renormalization=0,
              same_variant=same_phase_variant(True, 1, ACOUSTIC, False), riemann=ACOUSTIC)
    liquid_only = phase_table([LIQ, dict(GAS, wall_muscl=False)])
    from sphimpact.physics.phase_table import WFO
    assert list(liquid_only[:, WFO]) == [0.0, 1.0] and not both[:, WFO].any()
    fo = evaluate_rhs(y, phase, both, plane, np.zeros(d), ETA_H, Switches(**sw))[0]
    mu = evaluate_rhs(y, phase, both, plane, np.zeros(d), ETA_H, Switches(**sw, wall_muscl=1))[0]
    mixed = evaluate_rhs(y, phase, liquid_only, plane, np.zeros(d), ETA_H,
                         Switches(**sw, wall_muscl=1))[0]
    assert np.array_equal(mixed[:, gas], fo[:, gas])
    assert np.array_equal(mixed[:, ~gas], mu[:, ~gas])
    qx = d + 2
    near = xs < 0.25
    for sel in (gas & near, ~gas & near):
        assert sel.any() and np.any(fo[qx, sel] != mu[qx, sel])


def test_the_phase_key_needs_wall_muscl_and_one_phase_taking_it():
    """The per-phase key is a rule of the MUSCL wall pairs (refused without
    numerics.wall_muscl, and when no phase is left taking them); the wave
    scene with its gas first order at the walls fills WFO for the gas and its
    pocket marker phase (a copy of the gas row), not for the liquid, and still
    records the effect."""
    from sphimpact.errors import InputError
    from sphimpact.physics.phase_table import WFO
    with pytest.raises(InputError, match="phases.gas.wall_muscl"):
        load_scene("gas_pocket_2d", ["phases.gas.wall_muscl=false"])
    with pytest.raises(InputError, match="wall_muscl"):
        load_scene("dam_break_2d", ["phases.liquid.wall_muscl=false"])   # its only phase
    with pytest.raises(InputError, match="phases.gas.wall_muscl"):
        load_scene("gas_pocket_2d", ["numerics.wall_muscl=true", "phases.gas.wall_muscl=1"])
    sc = load_scene("wave_impact_2d", ["numerics.wall_muscl=true", "phases.gas.wall_muscl=false",
                                       "geometry.face_gap=2.5", "numerics.dx=0.25"])
    assert "wall_muscl" in sc.implied_effects()
    setup = sc.case.build(sc)
    names = list(sc.phases) + ["pocket"]
    col = dict(zip(names, setup.eos[:, WFO]))
    assert col == {"gas": 1.0, "liquid": 0.0, "pocket": 1.0}
