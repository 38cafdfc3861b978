"""The surface-respecting shift (``numerics.shifting_surface``, docs/METHOD.md
§3.3; physics/shifting.py shifting_finish): at a free surface the particles
whose position divergence shows a truncated support, and their same-phase
neighbours, keep v0 = u, while the bulk and the rows along a wall (whose
support the mirror ghosts complete) are shifted as without the key."""
from __future__ import annotations

import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.assembly import Engine
from sphimpact.engine.state import StateLayout
from sphimpact.errors import InputError

DX = 0.05           # 0.5 m of water in a 1 m tank: 10 rows of 20 particles
DEPTH = 0.5


def _evaluate(extra, jitter=0.1):
    """One RHS of the tank at rest with jittered positions and a small random
    velocity (the shift scales with the phase's largest speed); the engine."""
    sc = load_scene("tank_at_rest_2d", [f"numerics.dx={DX}", "numerics.shifting=true",
                                        *extra])
    setup = sc.case.build(sc)
    lay = StateLayout(2)
    rng = np.random.default_rng(7)
    n = setup.y.shape[1]
    setup.y[lay.x] += jitter * DX * rng.uniform(-1.0, 1.0, (2, n))
    setup.y[lay.momentum] = setup.y[lay.mass] * rng.uniform(-0.05, 0.05, (2, n))
    eng = Engine(sc, setup)
    eng.rhs(setup.y.copy())
    x = setup.y[lay.x]
    shift = eng.transport_velocity[:, :eng.n] - eng.u[:, :eng.n]
    return eng, x, shift


def test_surface_band_is_not_shifted_and_bulk_and_wall_rows_are():
    eng, x, shift = _evaluate(["numerics.shifting_surface=true"])
    moved = np.hypot(*shift) > 0.0
    depth_below = DEPTH - x[1]
    # the top row is at the surface (div r ~ 0.5 d there, < 0.75 d) and the next
    # rows within one support (2 h = 3 dx) of it are its neighbours: no shift
    assert not moved[depth_below < 1.0 * DX].any()
    assert not moved[depth_below < 2.0 * DX].any()
    # more than one support below the surface every particle is shifted: the
    # bottom rows along the floor, and those along the side walls, included
    # (the ghosts complete their div r to ~d)
    deep = depth_below > 4.5 * DX
    assert moved[deep].all()
    floor_rows = x[1] < 1.5 * DX
    assert moved[floor_rows].all()


def test_without_the_key_the_surface_is_shifted_outward_and_the_bulk_is_unchanged():
    eng0, x, shift0 = _evaluate([])
    eng1, _, shift1 = _evaluate(["numerics.shifting_surface=true"])
    top = (DEPTH - x[1]) < 1.0 * DX
    # Fickian shift down the kernel-sum gradient: the top row moves up, out of
    # the liquid (what the key prevents)
    assert shift0[1, top].mean() > 0.0
    assert (np.hypot(*shift0[:, top]) > 0.0).all()
    # where the key does not act, the shift is the same bit for bit
    keep = np.hypot(*shift1) > 0.0
    assert keep.sum() > 0.3 * eng1.n
    assert np.array_equal(shift1[:, keep], shift0[:, keep])


def test_position_divergence_counts_the_wall_ghosts():
    # the unperturbed lattice: along the floor and the side walls div r is the
    # dimension (the mirror ghosts complete the support; lattice-sum error, as in
    # the bulk, observed ~0.3 %: 2 % asserted), at the free surface it is ~half
    eng, x, _ = _evaluate([], jitter=0.0)
    divr = eng.ws.divr[:eng.n]
    depth_below = DEPTH - x[1]
    walls_not_top = depth_below > 3.5 * DX
    assert np.allclose(divr[walls_not_top], 2.0, rtol=0.02)
    top = depth_below < 1.0 * DX
    assert (divr[top] < 0.75 * 2).all()


def test_the_key_needs_shifting():
    with pytest.raises(InputError, match="numerics.shifting_surface"):
        load_scene("tank_at_rest_2d", ["numerics.shifting_surface=true"])
