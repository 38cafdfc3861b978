"""A spring-mounted bottom wall under the 1D gas column (docs/METHOD.md §3.7)
against the spring-wall piston model (docs/METHOD.md §5.5, sphimpact.theory,
tested alone in tests/workflow/test_spring_wall_theory.py).

Wall: 100 kg/m^2 on 1e6 Pa/m (linear modes 2.76 and 102 rad/s with the R1
column): soft enough that the wall recedes 0.20 m, a tenth of the gas layer,
and lowers the peak pressure from 3.94 p0 (fixed wall) to 3.58 p0.
"""
import numpy as np
import pytest

from sphimpact import theory
from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
from sphimpact.physics.spring_wall import wall_energy

WALL = ["wall.name=bottom", "wall.mass=100", "wall.stiffness=1e6"]


def _model(scene, res):
    g = scene.data["geometry"]
    gas = scene.data["phases"]["gas"]
    w = scene.data["wall"]
    return theory.spring_wall_piston(res.time, g["gas_below"], g["liquid"], g["gas_above"],
                                     scene.data["phases"]["liquid"]["rho0"], res.p0, gas["gamma"],
                                     w["mass"], w["stiffness"], w.get("damping", 0.0),
                                     g=scene.data["scene"]["gravity"])


@pytest.fixture(scope="module")
def run():
    scene = load_scene("gas_column_1d", WALL + ["numerics.t_end=1.0",
                                                "output.snapshot_every=0.5"])
    res = simulate(scene)
    return scene, res, _model(scene, res)


def test_first_peak_and_wall_displacement_match_the_model(run):
    """The issue's acceptance, 1 %, at dx = 0.125 m (measured: gauge peak at
    the probe -0.33 %, its time +0.23 %, the wall's largest recession -0.04 %,
    its time +0.3 %; the fixed-wall column at this dx: -0.07 %, +0.3 %)."""
    scene, res, ref = run
    p0 = res.p0
    p = res.probe_pressure[0]
    k, kr = int(np.argmax(p)), int(np.argmax(ref.p_b))
    assert (p[k] - p0) / (ref.p_b[kr] - p0) == pytest.approx(1.0, abs=0.01)
    assert res.time[k] == pytest.approx(res.time[kr], rel=0.01)
    s = res.columns["spring_displacement"][1]
    j, jr = int(np.argmin(s)), int(np.argmin(ref.s))
    assert s[j] == pytest.approx(ref.s[jr], rel=0.01)
    assert res.time[j] == pytest.approx(res.time[jr], rel=0.01)
    # the wall really moved: a tenth of the 2 m gas layer, and the peak is lower
    # than on the fixed wall (3.94 p0)
    assert s[j] < -0.19
    assert p[k] / p0 < 3.7
    # the pressure the wall feels (its pair force per area) follows the model too
    pw = res.columns["spring_pressure"][1]
    assert np.nanmax(pw) == pytest.approx(ref.p_b.max(), rel=0.01)


def test_energy_exchanged_with_the_wall_balances(run):
    """The wall's mechanical energy changes by the fluid's work minus the
    damper's dissipation (both integrated in the same RK stages: the
    identity holds to the integrator's error, measured 1e-14 of the work);
    fluid + wall energy never rises (the Riemann fluxes only dissipate;
    0.1 % of the energy exchanged, as for the fixed wall)."""
    scene, res, _ = run
    col = res.columns
    s, w = col["spring_displacement"][1], col["spring_velocity"][1]
    ew = wall_energy(scene.data["wall"], res.p0, s, w)
    work, diss = col["spring_work"][1], col["spring_dissipated"][1]
    assert np.max(np.abs(work)) > 3e4                   # J/m^2 went through the wall
    assert np.max(np.abs(ew - ew[0] - (work - diss))) < 1e-9 * np.max(np.abs(work))
    ef = res.kinetic_energy + res.potential_energy + res.internal_energy
    total = ef + ew + diss
    assert np.max(total - total[0]) < 1e-3 * np.max(res.kinetic_energy)
    # masses to round-off, the safeguard idle
    assert np.max(np.abs(res.phase_mass / res.phase_mass[:, :1] - 1.0)) < 1e-12
    assert np.sum(res.columns["wall_reflections"][1]) == 0
    assert "spring_wall" in res.effects


def test_damper_dissipates_what_the_model_does():
    """With a damper (c = 2000 Pa s/m) the recorded dissipation D and the
    wall's recession follow the model (2 % on D: it is a time integral of w^2,
    and w carries the acoustic ripples of the compressible liquid; measured
    -1.2 % on D at 1 s, -0.04 % on the recession), and D grows monotonically."""
    scene = load_scene("gas_column_1d", WALL + ["wall.damping=2000", "numerics.t_end=1.0",
                                                "output.snapshot_every=1.0"])
    res = simulate(scene)
    ref = _model(scene, res)
    d = res.columns["spring_dissipated"][1]
    assert np.all(np.diff(d) >= 0.0)
    assert d[-1] == pytest.approx(ref.dissipated[-1], rel=0.02)
    s = res.columns["spring_displacement"][1]
    assert s.min() == pytest.approx(ref.s.min(), rel=0.01)


def test_wall_at_rest_stays_at_rest():
    """No gravity, everything at p0: the fluid's force on the wall balances the
    back pressure p0 and the wall does not move (round-off: |s| < 1e-12 m,
    its pressure = p0 to 1e-12)."""
    scene = load_scene("gas_column_1d", WALL + ["scene.gravity=0", "numerics.t_end=0.05",
                                                "output.snapshot_every=0.05"])
    res = simulate(scene)
    assert "gravity" not in res.effects and "spring_wall" in res.effects
    s = res.columns["spring_displacement"][1]
    assert np.max(np.abs(s)) < 1e-12
    pw = res.columns["spring_pressure"][1][1:]
    assert np.max(np.abs(pw / res.p0 - 1.0)) < 1e-12


def _rhs_and_force(name):
    """dY/dt of a perturbed column state and the fluid's force on wall ``name``."""
    from sphimpact.engine.assembly import Engine
    scene = load_scene("gas_column_1d", [f"wall.name={name}", "wall.mass=100",
                                         "wall.stiffness=1e6", "scene.gravity=0",
                                         "numerics.dx=0.25"])
    setup = scene.case.build(scene)
    y = setup.y.copy()
    rng = np.random.default_rng(7)
    y[2] = y[2] * (1.0 + 0.01 * rng.standard_normal(y.shape[1]))     # masses: pressures
    y[3] = y[2] * rng.standard_normal(y.shape[1])                     # momenta: 1 m/s
    eng = Engine(scene, setup)
    dy = eng.rhs(y)
    return dy, eng.params.spring.force.copy(), setup.walls


def test_wall_force_is_the_reaction_to_the_fluid():
    """Momentum: the fluid's pairs among themselves cancel, so the fluid's
    total momentum change is minus the sum of the forces it puts on the two
    walls, summed pair by pair as the spring wall's force (to round-off)."""
    dy_b, f_b, walls = _rhs_and_force("bottom")
    dy_t, f_t, _ = _rhs_and_force("top")
    assert np.array_equal(dy_b, dy_t)       # which wall is sprung changes no fluid term
    total = dy_b[3].sum()
    scale = np.abs(dy_b[3]).max()
    assert abs(total + f_b[0] + f_t[0]) < 1e-12 * scale * dy_b.shape[1]
    # each pushes the fluid inward: the bottom wall up (f on the wall < 0)
    assert f_b[0] < 0 < f_t[0]


def test_time_step_limit_of_a_wall_against_liquid():
    """The contact pressure's stiffness in the wall velocity, rho c, damps the
    wall at the rate rho c / m: dt <= m / (rho c) over the particles near it,
    and dt <= 0.5 sqrt(m / k)."""
    from sphimpact.physics.spring_wall import spring_block, spring_time_step
    walls = np.array([[[0.0], [1.0], [0.0]]])
    sp = spring_block(walls, np.zeros((0, 1)), 4, 0, mass=10.0, stiffness=1e8)
    x = np.array([[0.05, 0.5]])
    rho = np.array([1000.0, 1000.0])
    c = np.array([1500.0, 1500.0])
    h = np.array([0.1, 0.1])
    # particle 0 is within the support 2h of the wall, particle 1 is not
    assert spring_time_step(1.0, sp, walls, x, rho, c, h, 2) == pytest.approx(10.0 / 1.5e6)
    assert spring_time_step(1.0, sp, walls, x[:, 1:], rho, c, h, 1) == pytest.approx(
        0.5 * np.sqrt(10.0 / 1e8))


def test_stored_run_summary_and_reference(run, tmp_path):
    """The stored run's summary (index.csv, the report) compares with the same
    model: the first peak within 1 %, the wall balance to 1e-9 of the work;
    the case's reference is the spring-wall model, not the fixed wall's."""
    import xarray as xr

    from sphimpact.io.store import write_run
    scene, res, ref = run
    path = write_run(res, tmp_path / "spring.nc")
    with xr.open_dataset(path, decode_times=False) as ds:
        out = scene.case.summary(ds, scene)
    assert abs(out["peak1_error"]) < 0.01 and abs(out["recession1_error"]) < 0.01
    assert out["wall_balance"] < 1e-9 and out["energy_rise"] < 1e-3
    model = scene.case.reference(scene)
    assert model.p_peak == pytest.approx(ref.p_b.max(), rel=1e-6)
    assert model.p_peak < 3.7 * model.p0            # the fixed wall's peak is 3.94 p0


def test_2d_floor_on_a_spring_settles_under_the_water_weight():
    """Dimension-generic: the 2D tank at rest (0.5 m of water, gauge pressure)
    on a spring-mounted floor (50 kg/m^2, 2e5 Pa/m, damper 4000 Pa s/m),
    released at s = 0: the floor sinks, overshoots (1.49 s_eq: a suddenly
    applied load on a damped spring) and settles at the static deflection
    s_eq = -rho g d / k, the water's weight per area over the stiffness
    (1 % at 2 s; measured +0.34 %), with the fluid's pressure on it rho g d
    (1 %, measured +0.3 %: the last of the oscillation); the floor's force per
    area is the pair sum over its length (A_w = the tank's 1 m)."""
    scene = load_scene("tank_at_rest_2d", ["numerics.dx=0.05", "numerics.t_end=2.0",
                                            "output.snapshot_every=1.0", "wall.name=floor",
                                            "wall.mass=50", "wall.stiffness=2e5",
                                            "wall.damping=4000"])
    res = simulate(scene)
    assert res.effects == ["gravity", "walls", "muscl", "spring_wall"]
    weight = 1000.0 * 9.81 * 0.5
    s = res.columns["spring_displacement"][1]
    assert s[-1] == pytest.approx(-weight / 2e5, rel=0.01)
    assert s.min() < -1.3 * weight / 2e5                     # it overshot first
    assert res.columns["spring_pressure"][1][-1] == pytest.approx(weight, rel=0.01)
    assert np.max(np.abs(res.phase_mass / res.phase_mass[:, :1] - 1.0)) < 1e-12
    assert np.sum(res.columns["wall_reflections"][1]) == 0
