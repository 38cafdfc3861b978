"""Liquid only: a free surface without gas (docs/METHOD.md §3.8, §8.7).

The tank at rest must stay at rest (no gas, no interface: the free surface,
the floor and the walls alone); the dam break's surge front is compared with
Martin & Moyce's (1952) measurement (published data in
sphimpact/validation/dam_break_2d/, tested for shape and source here)."""
import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
from sphimpact.engine.stepper import switches_tag
from sphimpact.errors import InputError
from sphimpact.validation import published, source_note

A = 0.05715     # Martin & Moyce's larger column: 2.25 in wide, 4.5 in high
MM = [f"geometry.column_width={A}", f"geometry.column_height={2 * A}",
      f"geometry.tank_length={16 * A}", f"geometry.tank_height={4 * A}",
      f"geometry.probe_height={0.2 * A}", "phases.liquid.c0=21.0"]


@pytest.fixture(scope="module")
def tank():
    scene = load_scene("tank_at_rest_2d", ["numerics.dx=0.025", "numerics.t_end=1.0",
                                            "output.snapshot_every=0.25"])
    return scene, simulate(scene)


def test_liquid_only_scene_runs_no_gas_code(tank):
    """No gas phase: no interface effect, so none of its loops is compiled
    (the stepper variant's interface switch is 0)."""
    from sphimpact.engine.assembly import active_effects, switches_for
    scene, res = tank
    assert res.effects == ["gravity", "walls", "muscl"]
    assert res.phase_names == ["liquid"]
    sw = switches_for(scene, active_effects(scene, scene.case.build(scene)))
    assert sw.interface == 0 and "i0" in switches_tag(sw)
    assert res.p0 == 0.0                          # gauge pressures


def test_tank_at_rest_stays_at_rest(tank):
    """Hydrostatic under a free surface at p = 0: after 1 s the largest speed
    is below 1e-3 sqrt(g d) (measured 3e-4 at dx = 0.02 m: the weakly
    compressible layer's acoustic settling), the surface stays flat to 1 % of
    dx, mass to round-off and the energy never rises (Riemann dissipation
    only). The floor probe reads rho g d to 3 %: it is a Shepard average of the
    particles within a support of the floor, centred ~1.2 dx above it
    (measured -2.4 % at dx = 0.02 m)."""
    scene, res = tank
    g, d, dx = 9.81, 0.5, 0.025
    speed = np.hypot(res.snapshots["u"], res.snapshots["v"]).max()
    assert speed < 1e-3 * np.sqrt(g * d)
    top = res.snapshots["y"].max(axis=1)
    assert np.max(np.abs(top - top[0])) < 0.01 * dx
    assert np.max(np.abs(res.phase_mass / res.phase_mass[:, :1] - 1.0)) < 1e-12
    e = res.kinetic_energy + res.potential_energy + res.internal_energy
    assert np.max(e - e[0]) <= 1e-9 * abs(e[0])
    assert res.probe_pressure[0][-1] == pytest.approx(1000.0 * g * d, rel=0.03)
    assert np.sum(res.columns["wall_reflections"][1]) == 0


def test_dam_break_front_follows_martin_moyce():
    """The column a wide and 2a high at 2a/dx = 20 (200 particles) to
    T = t sqrt(2g/a) = 4.6, with the scene's wall treatment (MUSCL wall pairs,
    first order towards a particle's own mirror, the standoff): the front lies
    between the experiments and the gate-free computations - ahead of Martin &
    Moyce's a = 2.25 in set by less than 12 % and nowhere behind it by more
    than 2 % (measured +1.2 to +9.4 %; with first-order wall pairs -5.0 to
    +1.8 %: the converged model runs ahead of the experiments, docs/METHOD.md
    §8.7), and behind Koshizuka & Oka's MPS computation where it has data
    (T < 3) by less than 15 % (measured 6.5 to 12.0 %); the front only
    advances, no particle is reflected at a wall."""
    scene = load_scene("dam_break_2d", MM + [f"numerics.dx={2 * A / 20}", "numerics.t_end=0.25",
                                             "output.snapshot_every=0.005"])
    res = simulate(scene)
    assert "renormalization" not in res.effects and "interface" not in res.effects
    front = scene.case.surge_front(res.snapshots["x"], res.snapshots["y"], 2 * A / 20)
    assert np.all(np.diff(front) >= -1e-12)
    cmp = scene.case.front_comparison(scene, res.snapshot_time, front)
    assert len(cmp) >= 6
    assert -0.02 < cmp["error"].min() and cmp["error"].max() < 0.12, cmp
    m = cmp["mps"].notna()
    vs_mps = cmp["sph"][m] / cmp["mps"][m] - 1.0
    assert m.sum() >= 3 and -0.15 < vs_mps.min() and vs_mps.max() < 0.0, cmp
    assert np.max(np.abs(res.phase_mass / res.phase_mass[:, :1] - 1.0)) < 1e-12
    assert np.sum(res.columns["wall_reflections"][1]) == 0


def test_published_data_tables():
    """Each table names its source and has increasing times; Martin & Moyce's
    fronts start from the column's width (Z > 1) and grow."""
    for name in ("martin_moyce_1952", "martin_moyce_1952_small", "koshizuka_oka_1996"):
        d = published("dam_break_2d", name)
        assert np.all(np.diff(d["T"]) > 0) and np.all(np.diff(d["Z"]) > 0)
        assert d["Z"][0] >= 1.0
        assert "doi" in source_note("dam_break_2d", name)
    bu = published("dam_break_2d", "buchner_2002")
    assert bu["T"].size > 50 and "Buchner" in source_note("dam_break_2d", "buchner_2002")
    with pytest.raises(FileNotFoundError):
        published("dam_break_2d", "nonexistent")


@pytest.mark.parametrize("override, field", [
    (["phases.liquid.p_ref=101325"], "phases.liquid.p_ref"),
    (["geometry.column_width=2.0"], "geometry.column_width"),
    (["geometry.probe_height=5.0"], "geometry.probe_height"),
    (["numerics.dx=0.007"], "numerics.dx"),
])
def test_dam_break_bad_inputs(override, field):
    with pytest.raises(InputError, match=field.replace(".", r"\.")):
        load_scene("dam_break_2d", override)


def test_dam_break_reaches_the_far_wall_when_buchner_measured_it():
    """The default column (H = 0.3 m, 2H wide, tank 5.366 H) at H/dx = 20 to
    t sqrt(g/H) = 3.6: the far-wall pressure rises past 0.3 rho g H within 5 %
    of the time Buchner (2002) measured (T = 2.59; measured -1.9 % here, -4.0 %
    at H/dx = 40 with the scene's wall treatment; +3.0 and +2.0 % with
    first-order wall pairs), the front arrives just before, and mass is
    conserved to round-off through the impact."""
    scene = load_scene("dam_break_2d", ["numerics.dx=0.015", "numerics.t_end=0.63",
                                        "output.snapshot_every=0.01"])
    res = simulate(scene)
    H, g = 0.3, 9.81
    ts = np.sqrt(g / H)
    m = scene.case.wall_pressure_metrics(res.time * ts, res.probe_pressure[0] / (1000 * g * H))
    assert m["wall_rise"] == pytest.approx(m["buchner_wall_rise"], rel=0.05)
    front = scene.case.surge_front(res.snapshots["x"], res.snapshots["y"], 0.015)
    arrival = res.snapshot_time[np.argmax(front >= 1.6098 - 0.03)] * ts
    assert 2.4 < arrival <= m["wall_rise"] + 0.05
    assert np.max(np.abs(res.phase_mass / res.phase_mass[:, :1] - 1.0)) < 1e-12
    # against TrixiParticles' converged WCSPH front of the same column (H/dx = 400):
    # measured -5.4 % at most here and -2.4 % at H/dx = 40 with the scene's wall
    # treatment (-9.1 % and -4.2 % with first-order wall pairs, docs/METHOD.md §8.7);
    # behind it, by less than 7 %
    cmp = scene.case.sph_ref_comparison(scene, res.snapshot_time, front, res.time,
                                        res.probe_pressure[0])
    assert -0.07 < cmp["front_vs_sph_ref_max"] < 0.0
    assert cmp["front_vs_sph_ref_max"] <= cmp["front_vs_sph_ref_mean"] < 0.0


def test_sph_reference_tables_and_comparison():
    """TrixiParticles' tables: its three runs' fronts within 1 % of each other
    up to T = 2.2 (its convergence, the spread the summary reports: 0.96 %), the front and wall
    pressure at its sensors in range; the comparison of its own front (scaled
    to H = 0.3 m) gives 0, of that front 2 % ahead +2 %; the sensors are found
    at 0.1 H and 0.267 H of the default column only."""
    fr = published("dam_break_2d", "trixiparticles_front")
    wall = published("dam_break_2d", "trixiparticles_wall")
    win = fr["T"] <= 2.2              # the comparison's window (before the far wall)
    for run in ("Z_wcsph_80", "Z_edac_400"):
        assert np.max(np.abs(fr[run][win] / fr["Z_wcsph_400"][win] - 1.0)) < 0.01
    # the column 2H wide: its outermost particle half a spacing (H/400) inside
    assert fr["Z_wcsph_400"][0] == pytest.approx(2.0 - 0.5 / 400, abs=1e-5)
    assert np.all(np.diff(fr["Z_wcsph_400"]) >= 0.0) and fr["Z_wcsph_400"][-1] < 5.366
    assert np.all(wall["P3_wcsph_400"] >= 0.0) and np.all(wall["P4_wcsph_400"] < 3.0)
    assert "TrixiParticles" in source_note("dam_break_2d", "trixiparticles_front")
    H, g = 0.3, 9.81
    ts = np.sqrt(g / H)
    t = fr["T"] / ts
    p = np.zeros_like(t)
    for probe, sensor in ((0.03, "P3"), (0.08, "P4"), (0.06, None)):
        scene = load_scene("dam_break_2d", [f"geometry.probe_height={probe}"])
        assert scene.case.sph_ref_sensor(scene) == sensor
    scene = load_scene("dam_break_2d")
    for scale, err in ((1.0, 0.0), (1.02, 0.02)):
        cmp = scene.case.sph_ref_comparison(scene, t, scale * fr["Z_wcsph_400"] * H, t, p)
        assert cmp["front_vs_sph_ref_max"] == pytest.approx(err, abs=1e-12)
        assert cmp["front_vs_sph_ref_mean"] == pytest.approx(err, abs=1e-12)
    mm = load_scene("dam_break_2d", MM + [f"geometry.probe_height={0.1 * 2 * A}",
                                          f"numerics.dx={A / 20}"])
    assert mm.case.sph_ref_sensor(mm) is None
    assert mm.case.sph_ref_comparison(mm, t, fr["Z_wcsph_400"] * H, t, p) == {}


def test_dam_break_standoff_runs_without_a_shift():
    """The scene's wall standoff (numerics.wall_standoff = 0.5) with
    numerics.shifting = false: the transport-velocity block is active (the
    effect recorded as 'shifting') but no Fickian shift is made (C_s = 0, no
    gradient sum): one RHS of the column moving towards the left wall and the
    floor, on a jittered lattice, gives v0 = u bit for bit for every particle
    at least 0.5 dx from both, and the approaching normal part scaled by
    delta / delta_s for those nearer (physics/walls.py wall_standoff)."""
    from sphimpact.engine.assembly import Engine
    from sphimpact.engine.state import StateLayout
    dx = 0.015
    scene = load_scene("dam_break_2d", [f"numerics.dx={dx}"])
    setup = scene.case.build(scene)
    lay = StateLayout(2)
    rng = np.random.default_rng(5)
    setup.y[lay.x] += 0.3 * dx * rng.uniform(-1.0, 1.0, setup.y[lay.x].shape)
    setup.y[lay.x] = np.maximum(setup.y[lay.x], 0.02 * dx)
    vel = np.array([[-0.3], [-0.2]])
    setup.y[lay.momentum] = setup.y[lay.mass] * vel
    eng = Engine(scene, setup)
    assert "shifting" in eng.effects and eng.shift == 0.0
    eng.rhs(setup.y.copy())
    x = setup.y[lay.x]
    v0 = eng.transport_velocity[:, :eng.n]
    u = eng.u[:, :eng.n]
    far = (x[0] >= 0.5 * dx) & (x[1] >= 0.5 * dx)
    assert far.sum() > 0.9 * eng.n
    assert np.array_equal(v0[:, far], u[:, far])
    near_left = (x[0] < 0.5 * dx) & (x[1] >= 0.5 * dx)
    assert near_left.any()
    assert np.allclose(v0[0, near_left], u[0, near_left] * x[0, near_left] / (0.5 * dx),
                       rtol=1e-12, atol=0.0)
    assert np.array_equal(v0[1, near_left], u[1, near_left])
