"""The cavitation effect (docs/METHOD.md §3.6): a liquid's pressure floored at
its phases.<name>.p_cavitation, in the EOS and in every pair's Riemann or
contact pressure.

References: the floored EOS's stored energy integrated by quadrature
(scipy.integrate.quad of max(p, p_cav)/rho^2); the pair flux of a state at
rest (-2 w p A, the geometry alone) scaled by p_cav / p; the exact
invariants (sum dm = sum dq = 0); the floor off (-inf) leaving the RHS
bitwise unchanged; Froude scaling of a pressure (x 1/ratio under CFS).
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from sphimpact.config.scene import load_scene
from sphimpact.engine.assembly import Engine, evaluate_rhs
from sphimpact.physics.eos import (PMIN, cavitating_internal_energy, eos_density,
                                   eos_pressure, internal_energy_table, phase_table,
                                   table_internal_energy)
from sphimpact.physics.fluxes import ACOUSTIC, EXACT
from sphimpact.workflow.campaign import froude_scaled

from pair_states import (ETA_H, GAS, LIQ, P0, assert_conserving_and_inert, jittered_lattice,
                         pack, switches, wall_particle_dq)

PCAV = 2339.0                         # Pa, water's vapour pressure at 20 C


def tables():
    """(gas, liquid) phase tables without and with the liquid's floor."""
    off = phase_table([GAS, LIQ])
    on = phase_table([GAS, dict(LIQ, p_cavitation=PCAV)])
    return off, on


sw = switches


def test_table_has_the_floor_only_when_given():
    off, on = tables()
    assert off[1, PMIN] == -np.inf and off[0, PMIN] == -np.inf
    assert on[1, PMIN] == PCAV and on[0, PMIN] == -np.inf


def test_stored_energy_of_the_floored_eos_is_its_integral():
    """e(rho) = int_{rho0}^{rho} max(p(r), p_cav)/r^2 dr (the energy the pair
    terms exchange with the volume work): the compiled table form and the
    reference form against quadrature, across the floor's density rho_cav.
    Tolerance 1e-9 relative to |e| + 1 J/kg: quad's own accuracy (~1e-12) and
    the round-off of the closed forms (differences of O(K/rho0) terms)."""
    off, on = tables()
    et = internal_energy_table(on)
    rc = eos_density(PCAV, LIQ["rho0"], LIQ["c0"], LIQ["gamma"], P0)
    assert 0.99 * LIQ["rho0"] < rc < LIQ["rho0"]   # c0 = 300: 1.3 per mil of expansion
    for rho in np.concatenate([np.linspace(0.97 * rc, rc, 5), np.linspace(rc, 1.01e3, 5)]):
        ref, _ = quad(lambda r: max(eos_pressure(r, 1000.0, 300.0, 7.0, P0), PCAV) / r ** 2,
                      LIQ["rho0"], rho, epsabs=0.0, epsrel=1e-13, points=[rc])
        tol = 1e-9 * (abs(ref) + 1.0)
        assert abs(table_internal_energy(et, 1, rho) - ref) < tol, rho
        assert abs(cavitating_internal_energy(rho, 1000.0, 300.0, 7.0, P0, PCAV) - ref) < tol
    # without a floor the table is the plain Tait energy, even far below rc
    e_off = internal_energy_table(off)
    r = 0.9 * rc
    ref, _ = quad(lambda q: eos_pressure(q, 1000.0, 300.0, 7.0, P0) / q ** 2, 1000.0, r,
                  epsabs=0.0, epsrel=1e-13)
    assert abs(table_internal_energy(e_off, 1, r) - ref) < 1e-9 * abs(ref)


def _pair(u_sep, liquid_right=True):
    """Two particles 0.1 m apart in 1D at rest density (p = p_ref exactly,
    m / omega = rho0), moving apart at +-u_sep."""
    x = np.array([[0.30, 0.40]])
    phase = np.array([1, 1 if liquid_right else 0], np.int64)
    omega = np.array([0.1, 0.1])
    rho0 = np.where(phase == 1, LIQ["rho0"], GAS["rho0"])
    u = np.array([[-u_sep, u_sep]])
    return pack(x, omega, rho0 * omega, u), phase


@pytest.mark.parametrize("rie", [ACOUSTIC, EXACT], ids=["acoustic", "exact"])
def test_separating_liquid_pair_pulls_with_the_cavitation_pressure(rie):
    """Two liquid particles flying apart at 1 m/s, first-order states (MUSCL
    would reconstruct this linear velocity field to one midpoint value: no
    jump; the random-state test below covers MUSCL): the acoustic star
    pressure p_ref - rho0 c0 u = 100842 - 300000 Pa is a tension (the exact
    solver's two rarefactions give one too); with the floor the pair pushes
    with p_cav instead: dq = (dq at rest) * p_cav / p_ref, to round-off
    (1e-12 relative: the same products but one factor), antisymmetric."""
    mus = False
    off, on = tables()
    y_rest, phase = _pair(0.0)
    dq_rest = evaluate_rhs(y_rest, phase, on, np.zeros((0, 3, 1)), np.zeros(1), ETA_H,
                           sw(mus, rie))[0][3]
    y, _ = _pair(1.0)
    dy_on = evaluate_rhs(y, phase, on, np.zeros((0, 3, 1)), np.zeros(1), ETA_H, sw(mus, rie))[0]
    dy_off = evaluate_rhs(y, phase, off, np.zeros((0, 3, 1)), np.zeros(1), ETA_H, sw(mus, rie))[0]
    assert np.all(dq_rest != 0.0) and dq_rest[0] == -dq_rest[1]
    # without the floor: tension (the pair pulls its particles together)
    assert np.sign(dy_off[3, 0]) == -np.sign(dq_rest[0])
    np.testing.assert_allclose(dy_on[3], dq_rest * PCAV / P0, rtol=1e-12)
    assert dy_on[3, 0] == -dy_on[3, 1]


def test_liquid_leaving_a_wall_pulls_it_with_the_cavitation_pressure():
    """A liquid particle leaving a wall at 1 m/s: the mirror contact gives
    p* = p - rho c u = -199 kPa without the floor, p_cav with it."""
    off, on = tables()
    dq = wall_particle_dq
    rest = dq(on, 0.0)
    assert rest > 0.0                                # the wall pushes the particle away
    assert dq(off, 1.0) < 0.0                        # tension: the wall pulls it back
    np.testing.assert_allclose(dq(on, 1.0), rest * PCAV / P0, rtol=1e-12)


def test_floor_conserves_mass_and_momentum_and_is_inert_when_off():
    """2D liquid lattice (16 x 16, jittered) with random velocities of +-5 m/s:
    rho0 c0 u ~ 1.5 MPa, so most pairs would be in tension; MUSCL and
    renormalisation on. Sum dm and sum dq vanish to round-off (1e-13 of
    sum |.|: see tests/engine/test_stage_conservation.py), the floor changes
    the RHS, and a floor of -inf gives bitwise the RHS without the effect."""
    y, phase = jittered_lattice(7)
    off, on = tables()
    inert = on.copy()
    inert[:, PMIN] = -np.inf
    assert_conserving_and_inert(y, phase, off, on, inert)


def test_scene_key_effect_disable_and_froude_scaling():
    """The key implies the effect; [effects] disable makes the engine's floor
    inert; Complete Froude Scaling scales p_cavitation as a pressure (1/40),
    Partial keeps it (the paper's PFS keeps the ambient pressure)."""
    over = {"phases.liquid.p_cavitation": PCAV, "numerics.dx": 0.25}
    sc = load_scene("gas_pocket_2d", over)
    assert "cavitation" in sc.implied_effects()
    e = Engine(sc, sc.case.build(sc), allocate=False)
    assert "cavitation" in e.effects and PCAV in e.params.eos[:, PMIN]
    sc_off = load_scene("gas_pocket_2d", dict(over, **{"effects.disable": ["cavitation"]}))
    e_off = Engine(sc_off, sc_off.case.build(sc_off), allocate=False)
    assert "cavitation" not in e_off.effects and np.all(e_off.params.eos[:, PMIN] == -np.inf)
    assert "cavitation" not in load_scene("gas_pocket_2d").implied_effects()
    cfs = froude_scaled(sc, 40.0, "cfs", "CFS")
    assert cfs.get("phases.liquid.p_cavitation") == pytest.approx(PCAV / 40, rel=1e-15)
    pfs = froude_scaled(sc, 40.0, "pfs", "PFS")
    assert pfs.get("phases.liquid.p_cavitation") == PCAV
