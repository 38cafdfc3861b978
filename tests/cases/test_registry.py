"""Scene kinds are found, not listed (cases/__init__.py): one module and one
built-in TOML per kind; an unknown kind is an input error, never a default."""
from __future__ import annotations

import tomllib

import pytest

from sphimpact.cases import CASE_DIR, Case, cases, get_case, kinds
from sphimpact.config.scene import load_scene
from sphimpact.errors import InputError


def test_every_kind_is_a_module_with_its_toml():
    assert {"gas_column_1d", "shock_tube_1d", "falling_patch_2d"} <= set(kinds())
    for kind, case in cases().items():
        assert isinstance(case, Case) and case.kind == kind
        data = tomllib.loads((CASE_DIR / f"{kind}.toml").read_text())
        assert data["scene"]["kind"] == kind
        sc = load_scene(kind)
        assert sc.case is case and sc.dim == case.dim
        assert case.particle_count(sc.data) == sc.case.build(sc).y.shape[1]


def test_unknown_kind_is_an_input_error():
    with pytest.raises(InputError) as exc:
        get_case("wave_tank_3d")
    assert exc.value.field == "scene.kind" and "known kinds" in str(exc.value)
    with pytest.raises(InputError) as exc:
        load_scene({"scene": {"kind": "falling_patch"}})
    assert exc.value.field == "scene.kind" and "falling_patch_2d" in str(exc.value)


def test_cost_estimate_counts_particles_and_right_hand_sides():
    """Case.cost: particles x t_end c_max / (cfl eta dx) x the integrator's
    stages; the 2D patch at dx = 0.1 m has 15,000 particles in the half tank
    (the geometry, not a sum of every geometry number)."""
    sc = load_scene("falling_patch_2d")
    assert sc.get("numerics.cfl") == 0.8          # the scene's default (ssprk3)
    steps = 0.75 * 700.0 / (0.8 * 1.5 * 0.1)
    assert sc.case.cost(sc) == pytest.approx(15000 * steps * 3)
    full = load_scene("falling_patch_2d", ["geometry.symmetry=false"])
    assert full.case.cost(full) == pytest.approx(2 * 15000 * steps * 3)
    # a step of SSPRK(4,3) costs four right-hand sides, as RK4's
    s43 = load_scene("falling_patch_2d", ["numerics.integrator=ssprk43"])
    assert s43.case.cost(s43) == pytest.approx(15000 * steps * 4)


def test_cost_follows_the_estimates_step_rule_where_gravity_sets_the_step():
    """Case.cost takes the estimate's steps (config/estimate.py initial_step):
    with a sound speed so low that 0.25 sqrt(h/g) < CFL h / c, the gravity
    limit sets the step (the dam break, 0.5 m/s: 0.0085 s against 0.0135 s)."""
    from sphimpact.config.estimate import estimate
    sc = load_scene("dam_break_2d", ["phases.liquid.c0=0.5"])
    est = estimate(sc)
    h = 1.5 * sc.get("numerics.dx")
    assert est.gravity_dt and est.dt == pytest.approx(0.25 * (h / 9.81) ** 0.5, rel=1e-12)
    assert sc.get("numerics.integrator") == "rk4"
    assert sc.case.cost(sc) == pytest.approx(
        est.particles * sc.get("numerics.t_end") / est.dt * 4, rel=1e-12)
