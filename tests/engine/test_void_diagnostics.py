"""Void diagnostics, recorded for every scene (docs/METHOD.md §3.4;
physics/shifting.py kernel_sums, engine/driver.py): the void-flagged
particles (position divergence below 0.75 d away from walls and the
interface) and the global volume balance (void fraction)."""
from __future__ import annotations

import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.assembly import Engine
from sphimpact.engine.driver import simulate
from sphimpact.engine.state import StateLayout

PATCH = ["numerics.dx=0.25", "numerics.t_end=0.02"]


def _with_hole(setup, centre, radius):
    """The setup without the particles inside a disc (a void cavity)."""
    lay = StateLayout(setup.dim)
    x = setup.y[lay.x]
    keep = np.hypot(x[0] - centre[0], x[1] - centre[1]) >= radius
    setup.y = np.ascontiguousarray(setup.y[:, keep])
    setup.phase = np.ascontiguousarray(setup.phase[keep])
    return int((~keep).sum())


def test_filled_scenes_have_no_void():
    for name, ov in (("falling_patch_2d", PATCH), ("gas_column_1d", ["numerics.t_end=0.02"])):
        r = simulate(load_scene(name, ov))
        assert np.nanmax(r.void_particles) == 0, name
        # a closed domain filled by lattice particles: the volumes add up to it;
        # over the run only the (weakly compressible) volume change of SPH-ALE,
        # dω/dt = ω ∇·v0, moves the sum: |void fraction| < 1e-6 (observed < 1e-7)
        assert np.nanmax(np.abs(r.void_fraction)) < 1e-6, name
        assert r.void_fraction[0] == pytest.approx(0.0, abs=1e-12)
        # every step records the bulk filling ratio (2D: particles away from walls
        # and the interface exist; the 1D column's are all within 2 h of one):
        # never below the global minimum, ~1 in a filled lattice (> 0.97)
        fb = r.filling_min_bulk
        if name == "falling_patch_2d":
            assert np.all(np.isfinite(fb)) and np.all(fb >= r.filling_min) and fb.min() > 0.97
        # the phase pressures of the rest state are the phases' p0
        assert np.allclose(r.phase_pressure[:, 0], r.phase_pressure[:, 0].mean(), rtol=1e-9)


def test_a_hole_in_the_liquid_is_flagged_and_shows_in_the_volume_balance():
    sc = load_scene("falling_patch_2d", PATCH)
    setup = sc.case.build(sc)
    # a 0.6 m hole in the middle of the patch (x in [0, 5], y in [1.5, 6.5] m)
    removed = _with_hole(setup, (2.5, 4.0), 0.6)
    eng = Engine(sc, setup)
    eng.rhs(setup.y.copy())
    n_void = int(eng.ws.void_count[0])
    # the ring of particles around the hole: of the order of its perimeter over dx
    # (2 pi 0.6 / 0.25 = 15 particles per ring), at least one ring, fewer than three
    assert 15 <= n_void <= 3 * 2 * np.pi * 0.6 / 0.25 + 6, n_void
    flagged = np.flatnonzero((eng.ws.near[:eng.n] == 0)
                             & (eng.ws.divr[:eng.n] < 0.75 * 2))
    lay = StateLayout(2)
    x = setup.y[lay.x][:, flagged]
    dist = np.hypot(x[0] - 2.5, x[1] - 4.0)
    assert dist.max() < 0.6 + 3 * 0.25         # all flagged particles border the hole
    # the bulk filling ratio: the smallest kernel sum of the particles with
    # near = 0, which the hole's ring lowers (a ring particle misses about a
    # third of its support: observed ~0.7) below any particle of the intact
    # bulk (>= 0.98: the lattice sum), and never below the global minimum
    fill = eng.ws.fill[:eng.n]
    bulk = eng.ws.near[:eng.n] == 0
    assert float(eng.ws.fillbulk[0]) == fill[bulk].min()
    assert eng.filling_min <= float(eng.ws.fillbulk[0]) < 0.9
    ring = np.zeros(eng.n, bool)
    ring[flagged] = True
    assert fill[bulk & ~ring].min() > float(eng.ws.fillbulk[0])
    # volume balance: the missing particles' volume
    omega = setup.y[lay.omega]
    assert 1 - omega.sum() / setup.domain_measure == pytest.approx(
        removed * 0.25 ** 2 / setup.domain_measure, rel=1e-12)


def test_bulk_position_divergence_is_the_dimension():
    sc = load_scene("falling_patch_2d", PATCH)
    setup = sc.case.build(sc)
    eng = Engine(sc, setup)
    eng.rhs(setup.y.copy())
    bulk = eng.ws.near[:eng.n] == 0
    # a full lattice neighbourhood: the trace of the moment matrix, d within the
    # kernel's lattice-sum error (observed ~0.3 %)
    assert np.allclose(eng.ws.divr[:eng.n][bulk], 2.0, rtol=0.02)
