"""The low_dissipation effect (docs/METHOD.md §2.3): a liquid's acoustic Riemann
solver with the dissipation limiter of Zhang, Hu & Adams 2017, in its
same-phase pairs and in its wall pairs that leave the wall.

References: the limiter's closed form (p* = the impedance-weighted mean
pressure where the pair separates, + Z_L Z_R/(Z_L + Z_R) eta du^2/c_m in weak
compression, the plain acoustic p* once eta du >= c_m); u* untouched; the
flux of a state at rest (-2 w p A, the geometry alone) scaled by p*/p; the
exact invariants (sum dm = sum dq = 0); a table without the limiter (0) giving
bitwise the RHS of the plain solver.
"""
from __future__ import annotations

import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.assembly import Engine, evaluate_rhs
from sphimpact.errors import InputError
from sphimpact.physics.eos import DLIM, phase_table
from sphimpact.physics.riemann import (acoustic_sample, acoustic_sample_lim, acoustic_star,
                                       acoustic_star_lim)
from sphimpact.workflow.campaign import froude_scaled

from pair_states import (ETA_H, GAS, LIQ, P0, assert_conserving_and_inert, jittered_lattice,
                         pack, switches as sw, wall_particle_dq)

LIM = 3.0                             # Zhang, Hu & Adams' eta


def tables():
    """(gas, liquid) phase tables without and with the liquid's limiter."""
    return phase_table([GAS, LIQ]), phase_table([GAS, dict(LIQ, dissipation_limiter=LIM)])


def test_table_has_the_limiter_only_when_given():
    off, on = tables()
    assert off[1, DLIM] == 0.0 and off[0, DLIM] == 0.0
    assert on[1, DLIM] == LIM and on[0, DLIM] == 0.0


def test_limited_solver_against_its_closed_form():
    """Random liquid-like states (Z ~ 3e5, |du| up to 2c): without a limiter
    the _lim functions are the plain solver bit for bit; with it, u* is the
    plain u* bit for bit, and p* follows the closed form (1e-12 relative to
    p: one product and one division of O(1) factors differ)."""
    rng = np.random.default_rng(3)
    for _ in range(2000):
        rl, rr = 1000.0 * rng.uniform(0.99, 1.01, 2)
        cl, cr = 300.0 * rng.uniform(0.98, 1.02, 2)
        pl, pr = P0 + 1e5 * rng.uniform(-1, 1, 2)
        ul, ur = rng.choice([1e-3, 1.0, 300.0]) * rng.uniform(-2, 2, 2)
        args = (rl, ul, pl, cl, rr, ur, pr, cr)
        plain = acoustic_star(*args)
        assert acoustic_star_lim(*args, 0.0) == plain
        assert acoustic_sample_lim(0.1, *args, 0.0) == acoustic_sample(0.1, *args)
        ps, us, _, _ = acoustic_star_lim(*args, LIM)
        assert us == plain[1]
        zl, zr, cm, du = rl * cl, rr * cr, 0.5 * (cl + cr), ul - ur
        mean = (zr * pl + zl * pr) / (zl + zr)
        if du <= 0.0:                   # separating: no tension from the velocity jump
            ref = mean
        elif LIM * du >= cm:            # a shock: the full upwind term
            ref = plain[0]
        else:                           # weak compression: quadratic in du
            ref = mean + zl * zr / (zl + zr) * LIM * du * du / cm
        assert abs(ps - ref) <= 1e-12 * abs(ref), (args, ps, ref)


def _pair(u_sep):
    """Two liquid particles 0.1 m apart in 1D at rest density (p = p_ref
    exactly), moving apart at +-u_sep."""
    x = np.array([[0.30, 0.40]])
    phase = np.array([1, 1], np.int64)
    omega = np.array([0.1, 0.1])
    return pack(x, omega, LIQ["rho0"] * omega, np.array([[-u_sep, u_sep]])), phase


def test_separating_liquid_pair_feels_no_velocity_tension():
    """Liquid particles flying apart at 1 m/s (first-order states): the plain
    solver's p* = p_ref - rho0 c0 u is a tension (-199 kPa); the limited one
    pushes with p_ref, exactly the flux of the pair at rest (1e-12: the same
    products); approaching at 1 m/s it adds rho0 c0 u f, f = eta 2u/c0."""
    off, on = tables()
    walls, grav = np.zeros((0, 3, 1)), np.zeros(1)
    rest = evaluate_rhs(*_pair(0.0), on, walls, grav, ETA_H, sw())[0][3]
    apart_on = evaluate_rhs(*_pair(1.0), on, walls, grav, ETA_H, sw())[0][3]
    apart_off = evaluate_rhs(*_pair(1.0), off, walls, grav, ETA_H, sw())[0][3]
    near_on = evaluate_rhs(*_pair(-1.0), on, walls, grav, ETA_H, sw())[0][3]
    assert np.sign(apart_off[0]) == -np.sign(rest[0])          # the plain solver pulls
    np.testing.assert_allclose(apart_on, rest, rtol=1e-12)
    c0, z = LIQ["c0"], LIQ["rho0"] * LIQ["c0"]
    pstar = P0 + z * 1.0 * (LIM * 2.0 / c0)                    # du = 2 m/s, p* = p + Z du f/2
    np.testing.assert_allclose(near_on, rest * pstar / P0, rtol=1e-12)
    assert near_on[0] == -near_on[1]


def test_liquid_at_a_wall_leaving_and_approaching():
    """A particle leaving the wall at 1 m/s is pushed with p (plain:
    p - rho c u = -199 kPa: the limiter); one approaching at 1 m/s with the
    full p + rho c u of the plain solver, bit for bit (the wall's
    impermeability: a limited term lets a particle in tension through it)."""
    off, on = tables()
    dq = wall_particle_dq
    rest = dq(on, 0.0)
    assert rest > 0.0 and dq(off, 1.0) < 0.0
    np.testing.assert_allclose(dq(on, 1.0), rest, rtol=1e-12)
    assert dq(on, -1.0) == dq(off, -1.0)
    np.testing.assert_allclose(dq(on, -1.0), rest * (P0 + LIQ["rho0"] * LIQ["c0"]) / P0,
                               rtol=1e-12)


def test_limiter_conserves_mass_and_momentum_and_is_inert_when_off():
    """2D liquid lattice (16 x 16, jittered) with random velocities of +-5 m/s,
    MUSCL and renormalisation on, a gas phase on one side (interface pairs):
    sum dm and sum dq vanish to round-off (1e-13 of sum |.|, as
    tests/engine/test_stage_conservation.py), the limiter changes the RHS,
    and a limiter of 0 gives bitwise the RHS without the effect."""
    y, phase = jittered_lattice(11, gas_beyond=1.2)
    off, on = tables()
    inert = on.copy()
    inert[:, DLIM] = 0.0
    assert_conserving_and_inert(y, phase, off, on, inert)


def test_scene_key_effect_disable_refusals_and_scaling():
    """The key implies the effect; [effects] disable gives the engine a zero
    limiter; a gas's limiter and one with the exact solver are refused naming
    the key (a free-surface liquid may have one); eta is dimensionless:
    Froude scaling keeps it."""
    over = {"phases.liquid.dissipation_limiter": LIM, "numerics.dx": 0.25}
    sc = load_scene("gas_pocket_2d", over)
    assert "low_dissipation" in sc.implied_effects()
    e = Engine(sc, sc.case.build(sc), allocate=False)
    liquid = list(sc.phases).index("liquid")
    assert "low_dissipation" in e.effects and e.params.eos[liquid, DLIM] == LIM
    assert np.count_nonzero(e.params.eos[:, DLIM]) == 1
    sc_off = load_scene("gas_pocket_2d", dict(over, **{"effects.disable": ["low_dissipation"]}))
    e_off = Engine(sc_off, sc_off.case.build(sc_off), allocate=False)
    assert "low_dissipation" not in e_off.effects and np.all(e_off.params.eos[:, DLIM] == 0.0)
    assert "low_dissipation" not in load_scene("gas_pocket_2d").implied_effects()
    with pytest.raises(InputError, match="phases.gas.dissipation_limiter"):
        load_scene("gas_pocket_2d", {"phases.gas.dissipation_limiter": LIM})
    with pytest.raises(InputError, match="phases.liquid.dissipation_limiter"):
        load_scene("gas_pocket_2d", dict(over, **{"numerics.riemann": "exact"}))
    assert "low_dissipation" in load_scene(
        "dam_break_2d", {"phases.liquid.dissipation_limiter": LIM}).implied_effects()
    for law in ("cfs", "pfs"):
        assert froude_scaled(sc, 40.0, law, law).get("phases.liquid.dissipation_limiter") == LIM
