"""Refinement zones: a graded initial lattice (docs/METHOD.md §2.8, config/refine.py).

What is checked, against independent references:
* the lattice: the particle volumes tile the box exactly (their sum is its
  measure), the count matches the light-weight estimate, split cells stay in
  their coarse cell, the finest box wins where boxes overlap;
* at rest: a fluid at uniform pressure p_b across 2:1 jumps (1D, and 2D with
  the re-entrant corner of a box) stays at rest to round-off with the
  momentum flux of p - p_b; with absolute pressures the packing keeps the
  1D disturbance below 1 % of p (10 % without);
* a wave crossing a jump: the water rarefaction of the water/air shock tube
  against the exact Riemann solution (physics/riemann.py): the graded run is
  no less accurate than the uniform coarse run, in both jump directions, and
  mass and momentum are conserved to round-off;
* the packing of the jumps (cases/setup.relax_jumps) brings the residual
  force of a uniform pressure down by the factors stated in METHOD §2.8; its
  pair search by volume class (each class's tree at its own radius) finds
  exactly the pairs, in the order, of a brute-force search over all images;
* the scene layer: cost and time-step estimates use the finest spacing,
  Froude scaling scales the boxes as lengths, TOML round trip.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from sphimpact.cases.setup import (class_pairs, graded_lattice, lattice, mirror_images,
                                   near_other_class, relax_jumps)
from sphimpact.config.estimate import estimate
from sphimpact.config.refine import graded_count
from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
from sphimpact.physics.riemann import riemann_profile
from sphimpact.workflow.analysis import cell_widths
from sphimpact.workflow.campaign import froude_scaled


def _box(lo, hi, dx, prefix="refine"):
    """Overrides of one refinement box (d = len(lo))."""
    out = {f"{prefix}.dx": [dx]}
    for a, ax in enumerate("xyz"[:len(lo)]):
        out[f"{prefix}.{ax}_lo"] = [lo[a]]
        out[f"{prefix}.{ax}_hi"] = [hi[a]]
    return out


# ---------------------------------------------------------------------------
# the lattice
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("lo, hi, dx, boxes", [
    ((0.0,), (1.0,), 0.1, [((0.5,), (1.0,), 2)]),
    ((0.0, 0.0), (1.0, 2.0), 0.1, [((0.0, 0.0), (0.5, 0.55), 2), ((0.1, 0.1), (0.3, 0.3), 4)]),
    ((-1.0, 0.0, 0.0), (1.0, 1.0, 0.5), 0.25, [((-0.5, 0.0, 0.0), (0.5, 0.5, 0.25), 3)]),
])
def test_graded_lattice_tiles_the_box(lo, hi, dx, boxes):
    x, omega = graded_lattice(lo, hi, dx, boxes)
    d = len(lo)
    measure = math.prod(h - l for l, h in zip(lo, hi))
    # the cells tile the box: sum of volumes = measure (to round-off of the sum)
    assert abs(omega.sum() - measure) <= 1e-12 * measure
    assert x.shape == (d, graded_count(lo, hi, dx, boxes))
    # every particle in the box, none twice
    assert np.all(x >= np.asarray(lo)[:, None]) and np.all(x <= np.asarray(hi)[:, None])
    assert len({tuple(np.round(c / (1e-9 * dx))) for c in x.T}) == x.shape[1]
    # a split particle's spacing is dx/k of the finest box holding its coarse cell's centre
    cell = np.floor((x - np.asarray(lo)[:, None]) / dx)
    centre = np.asarray(lo)[:, None] + (cell + 0.5) * dx
    k = np.ones(x.shape[1])
    for blo, bhi, kb in boxes:
        inside = np.all((centre >= np.asarray(blo)[:, None]) & (centre < np.asarray(bhi)[:, None]), 0)
        k[inside] = np.maximum(k[inside], kb)
    np.testing.assert_allclose(omega, (dx / k) ** d, rtol=1e-12)


def test_graded_lattice_without_boxes_is_the_lattice():
    x, omega = graded_lattice((0.0, 0.0), (1.0, 2.0), 0.1, [])
    assert np.array_equal(x, lattice((0.0, 0.0), (1.0, 2.0), 0.1))
    assert np.all(omega == 0.1 ** 2)


def _residual(x, omega, lo, hi):
    """max h |Gamma| over the particles near the jumps (relax_jumps with no step)."""
    return relax_jumps(x, omega, 1.5, lo, hi, max_iter=1)[1]


def test_packing_pair_search_is_the_brute_force_one():
    """class_pairs and near_other_class (one tree per volume class, queried
    at that class pair's radius) against all image pairs at once, on three
    nested 2:1 levels (8:1 overall) with jittered positions (no lattice
    ties at the radius): the same pairs, in the same order (i, then image),
    so the packing's sums are those of a single search."""
    lo, hi = (0.0, 0.0), (5.0, 5.0)        # larger than the boxes + 6 coarse supports
    x, omega = graded_lattice(lo, hi, 0.2, [((0.0, 0.0), (0.6, 0.6), 8), ((0.0, 0.0), (0.8, 0.8), 4),
                                             ((0.0, 0.0), (1.2, 1.0), 2)])
    rng = np.random.default_rng(3)
    x = x + 0.05 * np.sqrt(omega) * rng.standard_normal(x.shape)
    eta, d, n = 1.5, 2, x.shape[1]
    h = eta * omega ** (1.0 / d)
    vol, cls = np.unique(omega, return_inverse=True)
    assert len(vol) == 4
    h_cls = eta * vol ** (1.0 / d)
    reach = 2.0 * h.max()
    xa, sa = mirror_images(x, lo, hi, reach)
    r = np.sqrt(((xa[:, None, :] - x[:, :, None]) ** 2).sum(0))      # (n, images)
    hij = 0.5 * (h[:, None] + h[sa][None, :])
    for supports in (1.0, 6.0):
        who = np.flatnonzero(rng.random(n) < 0.5)
        i, k = class_pairs(x, who, xa, cls[sa], h_cls, supports)
        keep = (r[i, k] > 0.0) & (r[i, k] < supports * 2.0 * hij[i, k])
        ib, kb = np.nonzero((r[who] > 0.0) & (r[who] < supports * 2.0 * hij[who]))
        assert np.array_equal(i[keep], who[ib]) and np.array_equal(k[keep], kb)
        # beyond the exact radius only by the margin
        assert np.all(r[i, k] <= supports * 2.0 * hij[i, k] * (1.0 + 1e-8))
    other = np.abs(omega[sa][None, :] / omega[:, None] - 1.0) > 1e-9
    want = np.flatnonzero(np.any(other & (r > 0.0) & (r < 6.0 * 2.0 * hij), axis=1))
    got = near_other_class(x, xa, cls[sa], cls, vol, h_cls, 6.0)
    assert 0 < len(got) < n and np.array_equal(got, want)


@pytest.mark.parametrize("lo, hi, dx, box, before, after", [
    # measured (METHOD §2.8): 1D 0.141 -> 1.6e-3; 2D 0.156 -> 0.0155 (the box's
    # re-entrant corner limits it; the lattice would wander off beyond 1/4 spacing)
    ((0.0,), (1.0,), 0.005, ((0.7,), (1.0,), 2), 0.10, 2.5e-3),
    ((0.0, 0.0), (3.0, 3.0), 0.1, ((0.0, 0.0), (1.5, 1.5), 2), 0.10, 0.02),
])
def test_packing_reduces_the_force_of_a_uniform_pressure(lo, hi, dx, box, before, after):
    x, omega = graded_lattice(lo, hi, dx, [box])
    assert _residual(x, omega, lo, hi) > before          # the raw jump
    xr, res, shift = relax_jumps(x, omega, 1.5, lo, hi)
    assert res < after
    assert shift <= 0.25 + 1e-12                         # stays near its lattice site
    assert abs(_residual(xr, omega, lo, hi) - res) <= 1e-12


# ---------------------------------------------------------------------------
# at rest, and a wave through a jump (1D water/air tube, exact Riemann solution)
# ---------------------------------------------------------------------------

T_END = 2.0e-4      # the rarefaction head reaches x = 0.20 m, the air shock 0.57 m: no wall


def _tube(**over):
    return simulate(load_scene("shock_tube_1d", {"numerics.t_end": T_END,
                                                "output.snapshot_every": T_END / 4, **over}))


def _l1_and_band(r):
    """(L1(p) as tests/cases/test_shock_tube_1d.py, max |p - p_exact| over the
    water's rarefaction and star state x in [0.25, 0.48]), both over p_L - p_R."""
    scene = load_scene(r.scene)
    left, right = scene.case.exact_states(scene)
    x = r.snapshots["x"][-1]
    o = np.argsort(x)
    x, p = x[o], r.snapshots["p"][-1][o]
    ex = riemann_profile(x, float(r.snapshot_time[-1]), 0.5, left, right)["p"]
    jump = left["p"] - right["p"]
    band = (x > 0.25) & (x < 0.48)
    return (float(np.sum(cell_widths(x, 1.0) * np.abs(p - ex)) / jump),
            float(np.max(np.abs(p - ex)[band]) / jump))


@pytest.fixture(scope="module")
def tubes():
    jumps = {"uniform": {}, "fine|coarse": _box((0.0,), (0.35,), 0.0025),
             "coarse|fine": _box((0.35,), (1.0,), 0.0025)}
    return {name: _tube(**over) for name, over in jumps.items()}


@pytest.mark.parametrize("jump", ["fine|coarse", "coarse|fine"])
def test_rarefaction_crosses_a_jump_without_spurious_reflection(tubes, jump):
    """The water rarefaction (head at 1500 m/s) crosses the 2:1 jump at 0.35 m;
    a reflection would stand in the star state behind it. Bound: the graded
    run's errors do not exceed the uniform coarse run's (measured, fine|coarse
    / coarse|fine vs uniform dx = 0.005 m: L1 0.0119 / 0.0116 vs 0.0135, band
    1.0 % / 1.3 % vs 2.3 %; uniform 0.0025 m: 0.0083, 0.33 %; coarse|fine
    without packing: 0.0179, 2.9 %: the packing is what keeps the bound)."""
    l1_u, band_u = _l1_and_band(tubes["uniform"])
    l1, band = _l1_and_band(tubes[jump])
    assert l1 <= l1_u and band <= band_u, (l1, l1_u, band, band_u)


@pytest.mark.parametrize("jump", ["fine|coarse", "coarse|fine"])
def test_mass_is_conserved_across_a_jump(tubes, jump):
    m = tubes[jump].phase_mass
    assert np.max(np.abs(m[:, -1] / m[:, 0] - 1.0)) < 1e-13


def test_momentum_is_conserved_across_a_jump():
    """Open tube (no walls): every force is a pair term, antisymmetric also with
    p - p_b, so the total momentum stays 0 to round-off."""
    r = _tube(**{"geometry.walls": False}, **_box((0.35,), (1.0,), 0.0025))
    q = r.snapshots["u"] * r.snapshots["mass"]
    assert np.max(np.abs(q.sum(axis=1))) <= 1e-13 * np.max(np.abs(q).sum(axis=1))


@pytest.mark.parametrize("packing", [True, False])
def test_fluid_at_rest_at_the_background_pressure_stays_at_rest_1d(packing):
    p = 1.0e5      # both sides: no wave; the jump is in the water
    r = _tube(**{"left.p": p, "right.p": p, "refine.packing": packing,
                 "refine.background_pressure": p}, **_box((0.35,), (1.0,), 0.0025))
    assert np.max(np.abs(r.snapshots["u"])) < 1e-9
    assert np.max(np.abs(r.snapshots["p"] - p)) < 1e-9 * p


def test_packing_keeps_water_at_rest_across_a_jump_1d():
    """Absolute pressures (p_b = 0): the jump in the water at 0.35 m disturbs
    the rest state by 10 % of p without packing (a 1.4e-3 relative density
    error in water at c = 1500 m/s: 9 mm/s), by 0.49 % with it (measured
    0.101 and 0.0049 at p = 1e5 Pa over 2e-4 s); bounds 5 % and 1 %."""
    p = 1.0e5
    dev = {}
    for packing in (True, False):
        r = _tube(**{"left.p": p, "right.p": p, "refine.packing": packing},
                  **_box((0.35,), (1.0,), 0.0025))
        dev[packing] = np.max(np.abs(r.snapshots["p"] - p)) / p
    assert dev[False] > 0.05 and dev[True] < 0.01, dev


def test_gas_at_rest_around_a_refined_box_stays_at_rest_2d():
    """The falling patch without gravity, a box with a re-entrant corner in the
    gas and one edge through the liquid, p_b = the rest pressure p0: at rest
    to round-off for 0.01 s (with absolute pressures the corner drives the gas
    at ~35 m/s within 20 ms, METHOD §2.8)."""
    p0 = 1.2 * 343.0 ** 2 / 1.4
    sc = load_scene("falling_patch_2d", {"scene.gravity": 0.0, "numerics.dx": 0.25,
                                         "numerics.t_end": 0.01, "output.snapshot_every": 0.005,
                                         "refine.background_pressure": p0,
                                         **_box((0.0, 0.0), (6.0, 2.0), 0.125)})
    r = simulate(sc)
    assert r.snapshots["x"].shape[1] == sc.case.particle_count(sc.data) == 2400 + 192 * 3
    speed = np.hypot(r.snapshots["u"], r.snapshots["v"])
    assert np.max(speed) < 1e-9
    m = r.phase_mass
    assert np.max(np.abs(m[:, -1] / m[:, 0] - 1.0)) < 1e-13


# ---------------------------------------------------------------------------
# the scene layer
# ---------------------------------------------------------------------------

def test_estimates_use_the_finest_spacing():
    base = load_scene("falling_patch_2d", {"numerics.dx": 0.25})
    ref = load_scene("falling_patch_2d", {"numerics.dx": 0.25, **_box((0.0, 0.0), (6.0, 2.0), 0.125)})
    fine = load_scene("falling_patch_2d", {"numerics.dx": 0.125})
    assert estimate(ref).dt == pytest.approx(estimate(fine).dt, rel=1e-12)
    assert estimate(ref).particles == 2400 + 192 * 3 < estimate(fine).particles
    assert ref.case.cost(ref) / base.case.cost(base) == pytest.approx(2 * 2976 / 2400, rel=1e-12)


def test_froude_scaling_scales_the_boxes():
    sc = load_scene("falling_patch_2d", {"numerics.dx": 0.25, **_box((0.0, 0.0), (6.0, 2.0), 0.125)})
    m = froude_scaled(sc, 40.0, "cfs", "R1_cfs")
    assert m.get("refine.dx") == pytest.approx([0.125 / 40], rel=1e-15)
    assert m.get("refine.x_hi") == pytest.approx([6.0 / 40], rel=1e-15)
    assert m.get("refine.y_hi") == pytest.approx([2.0 / 40], rel=1e-15)
    assert m.case.particle_count(m.data) == sc.case.particle_count(sc.data)


def test_scene_round_trip_and_no_table_without_boxes():
    sc = load_scene("gas_pocket_2d", {"numerics.dx": 0.25, "refine.packing": False,
                                      **_box((0.0, 0.0), (2.5, 2.5), 0.125)})
    again = load_scene(sc.to_dict())
    assert again.content_hash() == sc.content_hash() and again.to_toml() == sc.to_toml()
    assert "[refine]" in sc.to_toml()
    assert "refine" not in load_scene("gas_pocket_2d").data
