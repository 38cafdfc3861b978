"""The mass_ratio_limit effect (docs/METHOD.md §2.8): a same-phase pair whose
masses m = rho omega differ by more than the phase's max_mass_ratio exchanges
no mass; its interface moves with the contact, as a two-phase pair's.

References: the two-phase (contact) treatment of the same two particles,
computed by the interface loop when the second particle belongs to a copy of
the first one's phase (physics/fluxes.contact_loop); the exact invariants
(sum dm = sum dq = 0); a table without the limit (inf) giving bitwise the RHS
of the scheme without the effect.
"""
from __future__ import annotations

import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.assembly import Engine, evaluate_rhs
from sphimpact.errors import InputError
from sphimpact.physics.eos import MRAT, phase_table
from sphimpact.workflow.campaign import froude_scaled

from pair_states import (ETA_H, GAS, LIQ, assert_conserving_and_inert, jittered_lattice, pack,
                         switches as sw)


def _gas_pair(mass_ratio):
    """Two gas particles 0.1 m apart in 1D, particle 1 lighter by mass_ratio
    (its volume smaller, its density 1 % above rest), approaching at 3 and 1
    m/s: without shifting v0 = u, and the SPH-ALE mass flux 2 w rho_E (u_E -
    v0_ij).A is not zero (u_E is the Riemann state, v0_ij the mean)."""
    x = np.array([[0.30, 0.40]])
    omega = np.array([0.1, 0.1 / mass_ratio])
    rho = GAS["rho0"] * np.array([1.0, 1.01])
    return pack(x, omega, rho * omega, np.array([[3.0, -1.0]]))


def _rhs(y, phase, table):
    return evaluate_rhs(y, phase, table, np.zeros((0, 3, 1)), np.zeros(1), ETA_H, sw())[0]


def test_table_has_the_limit_only_when_given():
    off = phase_table([GAS, LIQ])
    on = phase_table([dict(GAS, max_mass_ratio=16.0), LIQ])
    assert np.all(np.isinf(off[:, MRAT]))
    assert on[0, MRAT] == 16.0 and np.isinf(on[1, MRAT])


def test_unequal_pair_exchanges_no_mass_and_is_the_contact_pair():
    """Mass ratio 20 against a limit of 16: no mass flux (exactly 0); the
    momentum and volume rates are those of the two particles as a two-phase
    pair of identical phases (the contact loop; 1e-14 relative: the same
    formulas, reached through another loop) and the momentum antisymmetric.
    Below the limit (ratio 10) the pair exchanges mass as without it,
    bit for bit."""
    phase = np.array([0, 0], np.int64)
    off = phase_table([GAS])
    on = phase_table([dict(GAS, max_mass_ratio=16.0)])
    y = _gas_pair(20.0)
    dy_off, dy_on = _rhs(y, phase, off), _rhs(y, phase, on)
    assert abs(dy_off[2, 0]) > 0.0 and dy_off[2, 0] == -dy_off[2, 1]    # SPH-ALE exchanges mass
    assert np.all(dy_on[2] == 0.0)
    assert dy_on[3, 0] == -dy_on[3, 1] != 0.0
    # the same particles as two phases (the second a copy of the gas): the contact treatment
    two = phase_table([GAS, GAS])
    dy_iface = _rhs(y, np.array([0, 1], np.int64), two)
    np.testing.assert_allclose(dy_on[1:], dy_iface[1:], rtol=1e-14, atol=0.0)
    assert not np.allclose(dy_off[1], dy_on[1])   # volume rates: u* is not the mean v0 here
    y10 = _gas_pair(10.0)
    assert np.array_equal(_rhs(y10, phase, on), _rhs(y10, phase, off))


def test_limit_conserves_mass_and_momentum_and_is_inert_when_off():
    """2D liquid lattice (16 x 16, jittered, volumes +-10 %) with random
    velocities, MUSCL and renormalisation, a gas phase beyond x = 1.2 m; a
    liquid limit of 1.1 locks the pairs whose masses differ by more than 10 %
    (a fraction of them): sum dm and sum dq vanish to round-off, the RHS
    changes, and an infinite limit gives bitwise the RHS without the effect."""
    y, phase = jittered_lattice(5, gas_beyond=1.2)
    off = phase_table([GAS, LIQ])
    on = phase_table([GAS, dict(LIQ, max_mass_ratio=1.1)])
    inert = on.copy()
    inert[:, MRAT] = np.inf
    assert_conserving_and_inert(y, phase, off, on, inert)


def test_scene_key_effect_disable_refusals_and_scaling():
    """The key implies the effect (any phase: the drained particles of
    docs/METHOD.md §8.2 are gas); [effects] disable gives the engine an
    infinite limit; a ratio <= 1 is refused naming the key; the ratio is
    dimensionless: Froude scaling keeps it."""
    over = {"phases.gas.max_mass_ratio": 16.0, "numerics.dx": 0.25}
    sc = load_scene("falling_patch_2d", over)
    assert "mass_ratio_limit" in sc.implied_effects()
    e = Engine(sc, sc.case.build(sc), allocate=False)
    gas = list(sc.phases).index("gas")
    assert "mass_ratio_limit" in e.effects and e.params.eos[gas, MRAT] == 16.0
    assert np.count_nonzero(np.isfinite(e.params.eos[:, MRAT])) == 1
    sc_off = load_scene("falling_patch_2d",
                        dict(over, **{"effects.disable": ["mass_ratio_limit"]}))
    e_off = Engine(sc_off, sc_off.case.build(sc_off), allocate=False)
    assert "mass_ratio_limit" not in e_off.effects
    assert np.all(np.isinf(e_off.params.eos[:, MRAT]))
    assert "mass_ratio_limit" not in load_scene("falling_patch_2d").implied_effects()
    with pytest.raises(InputError, match="phases.gas.max_mass_ratio"):
        load_scene("falling_patch_2d", {"phases.gas.max_mass_ratio": 1.0})
    for law in ("cfs", "pfs"):
        assert froude_scaled(sc, 40.0, law, law).get("phases.gas.max_mass_ratio") == 16.0
