"""2D breaking-wave impact (cases/wave_impact_2d.py, docs/METHOD.md §8.6):
the initial shape, velocity and pressure; the incompressible pressure solver
alone; a coarse impact: pocket closure, the crest-tip arrival, the pocket
marker phase, conservation, the stored outputs."""
import numpy as np
import pytest

from sphimpact.cases.setup import incompressible_pressure
from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
from sphimpact.engine.state import StateLayout
from sphimpact.errors import InputError


def test_incompressible_pressure_of_a_layer_at_rest_is_hydrostatic():
    """Laplace's equation with p = p_s half a cell above the top cells and the
    hydrostatic gradient on the floor has the linear solution: exact."""
    nx, ny, dx, rho, g = 7, 12, 0.25, 1000.0, 9.81
    mask = np.zeros((nx, ny), bool)
    mask[:, :8] = True                       # depth 2 m
    p = incompressible_pressure(mask, dx, rho, g, 1e5)
    y = (np.arange(ny) + 0.5) * dx
    ref = 1e5 + rho * g * (2.0 - y[:8])
    assert np.max(np.abs(p[:, :8] - ref[None, :])) < 1e-8 * 1e5
    assert np.all(np.isnan(p[:, 8:]))


def _scene(**sets):
    return load_scene("wave_impact_2d", sets)


def test_initial_shape_velocity_and_pressure():
    sc = _scene(**{"numerics.dx": 0.125})
    setup = sc.case.build(sc)
    lay = StateLayout(2)
    y = setup.y
    x, z = y[0], y[1]
    liq = setup.phase == sc.phases.index("liquid")
    g = sc.data["geometry"]
    dx = 0.125
    # the lattice is aligned with every edge: the liquid area is exact
    area = (g["length"] * g["trough_depth"]
            + g["body_length"] * (g["crest_top"] - g["trough_depth"])
            + g["overhang"] * (g["crest_top"] - g["crest_bottom"]))
    assert np.sum(y[lay.omega][liq]) == pytest.approx(area, rel=1e-12)
    assert setup.phase_names == ["gas", "liquid", "pocket"]
    assert not np.any(setup.phase == 2)          # the pocket phase is empty until closure
    u = y[lay.momentum][0] / y[lay.mass]
    U = sc.data["wave"]["speed"]
    assert np.all(u[~liq] == 0.0)
    assert np.all(u[liq & (z < g["trough_depth"])] == 0.0)
    assert np.all(u[liq & (z > g["crest_bottom"])] == U)
    # continuity inside the liquid: neighbouring liquid particles differ by at
    # most the smooth step's largest slope, 1.5 U / (crest_bottom - trough_depth)
    # per metre (no rho c dU water hammer, 5.6 MPa for a jump of U)
    key = {(round(a / dx - 0.5), round(b / dx - 0.5)): k for k, (a, b) in enumerate(zip(x, z))}
    jump = 0.0
    for (i, j), k in key.items():
        for nb in ((i + 1, j), (i, j + 1)):
            m = key.get(nb)
            if m is not None and liq[k] and liq[m]:
                jump = max(jump, abs(u[k] - u[m]))
    slope = 1.5 * U / (g["crest_bottom"] - g["trough_depth"])
    assert 0.5 * slope * dx < jump <= slope * dx * (1 + 1e-12)
    # the initial liquid pressure: continuous (no hydrostatic jump between the 5 m
    # body and the 2 m trough), between the two hydrostatic columns at the floor
    from sphimpact.engine.assembly import snapshot_fields
    p = snapshot_fields(y, setup.phase, setup.eos, 1.5)["p"]
    rho_g = 1000.0 * 9.81
    floor = liq & (z < dx)
    assert np.all(p[floor] > setup.p0 + rho_g * (2.0 - dx))
    assert np.all(p[floor] < setup.p0 + rho_g * 5.0)
    assert np.all(p[~liq] == pytest.approx(setup.p0, rel=1e-12))


@pytest.mark.parametrize("sets, field", [
    ({"geometry.overhang": 2.5}, "geometry.overhang"),
    ({"geometry.crest_bottom": 1.5}, "geometry.trough_depth"),
    ({"gauges.count": 2.5}, "gauges.count"),
    ({"gauges.top": 9.0}, "gauges.top"),
    ({"numerics.dx": 0.3}, "numerics.dx"),
])
def test_bad_geometry_names_the_field(sets, field):
    with pytest.raises(InputError) as e:
        _scene(**sets)
    assert e.value.field == field


# a coarse impact: the crest tip 1 m from the wall (dx 0.25 m, 1,536 particles)
COARSE = {"numerics.dx": 0.25, "geometry.face_gap": 2.5, "numerics.t_end": 0.3,
          "output.snapshot_every": 0.01}


@pytest.fixture(scope="module")
def coarse():
    sc = _scene(**COARSE)
    return sc, simulate(sc)


def test_pocket_closes_and_is_marked(coarse):
    sc, res = coarse
    a = res.extra_attrs
    # the foremost crest particle's centre starts dx/2 behind the tip, 1.125 m
    # from the wall, and arrives at 1.5 dx from it: 0.75 m at 8 m/s, 0.094 s
    # ballistically (observed 0.098 s: the gas cushion slows the crest)
    assert a["crest_arrival_time"] == pytest.approx(0.75 / 8.0, rel=0.1)
    # closure: the last gas link through the film breaks (observed 12 ms after
    # the arrival, while the film under the tip is squeezed)
    assert a["crest_arrival_time"] - 0.005 < a["pocket_closure_time"] < a["crest_arrival_time"] + 0.03
    assert a["pocket_particles"] > 10
    k = res.phase_names.index("pocket")
    closed = res.time >= a["pocket_closure_time"]
    assert np.all(np.isnan(res.case_outputs["pocket_pressure"][2][~closed]))
    assert np.all(np.isfinite(res.case_outputs["pocket_area"][2][closed][1:]))
    # the entrapped gas is compressed: above the ambient gas' pressure
    assert np.nanmax(res.phase_pressure[k]) > 1.1 * res.p0
    # marker relabelling moves mass between gas and pocket, never creates any
    gas = res.phase_mass[0] + res.phase_mass[k]
    assert np.max(np.abs(gas / gas[0] - 1.0)) < 1e-12
    liq = res.phase_mass[1]
    assert np.max(np.abs(liq / liq[0] - 1.0)) < 1e-13
    # the wall standoff keeps every particle in front of the walls: the
    # reflection safeguard never acts (docs/METHOD.md §3.2)
    assert np.sum(res.columns["wall_reflections"][1]) == 0
    # the last snapshot knows the pocket particles
    assert np.sum(res.snapshots["phase"][-1] == k) == a["pocket_particles"]


def test_outputs_are_stored_with_the_gauge_heights(coarse, tmp_path):
    from sphimpact.io.store import read_run, write_run
    sc, res = coarse
    path = write_run(res, tmp_path / "wave.nc")
    with read_run(path) as ds:
        assert ds["wall_pressure"].dims == ("gauge", "time")
        assert ds["gauge_height"].attrs["units"] == "m"
        assert np.allclose(ds["gauge_height"].values, np.linspace(0.25, 6.25, 25))
        assert np.array_equal(ds["wall_pressure"].values, res.probe_pressure)
        assert float(ds.attrs["pocket_closure_time"]) == res.extra_attrs["pocket_closure_time"]
        s = sc.case.summary(ds, sc)
    assert s["wall_impulse"] > 0 and s["wall_pressure_max"] > res.p0
    assert s["pocket_peaks"] >= 1 and s["pocket_p_max"] > res.p0


def test_first_compression_against_the_pocket_model(coarse, tmp_path):
    """The Bagnold-type model (sphimpact/wave_theory.py) started from the
    pocket at closure: observed at dx = 0.25 m, first peak +2.8 % (2.29 p0),
    its time since closure +11.5 % (93.1 ms against 83.5 ms). Asserted: 5 %
    and 20 % (a coarse, 4-particle crest; finer runs: docs/METHOD.md §8.6)."""
    from sphimpact.io.store import to_dataset
    sc, res = coarse
    s = sc.case.summary(to_dataset(res), sc)
    assert 300.0 < s["ref_effective_mass"] < 600.0     # kg/m^2 (half-source estimate ~480)
    assert abs(s["p_max_error"]) < 0.05
    closed = s["pocket_closed_at"]
    assert (s["pocket_t_max"] - closed) == pytest.approx(s["ref_t_max"] - closed, rel=0.2)


def test_relabelling_rebuilds_the_neighbour_list():
    """Engine.set_phase (the pocket marker) changes the pair classes: the next
    stage must rebuild the Verlet list (an infinite displacement fails its
    check; a NaN would not: NaN comparisons are false)."""
    from sphimpact.engine.assembly import Engine
    sc = _scene(**COARSE)
    setup = sc.case.build(sc)
    eng = Engine(sc, setup)
    y = setup.y.copy()
    buf = np.zeros((eng.rows.n, 64))
    eng.advance(y, 1.0, 1e-12, buf, budget=2)         # steps per call: the budget
    builds = eng.n_builds
    eng.advance(y, 1.0, 1e-12, buf, budget=1)
    assert eng.step == 3 and eng.n_builds == builds    # the list is still valid
    gas = np.flatnonzero(eng.phase == 0)[:5]
    eng.set_phase(eng.ws.order[gas], 2)
    eng.advance(y, 1.0, 1e-12, buf, budget=1)
    assert eng.step == 4 and eng.n_builds == builds + 1
    assert np.sum(eng.phase == 2) == 5


def test_complete_froude_scaling_is_the_full_scale_run(coarse):
    """CFS at 1:40 (sound speeds and p0 scaled too: the same run in other
    units, docs/METHOD.md §4): Froude-scaled back, the pocket and wall
    pressures equal scale 1's (observed 4e-13 and 2e-11 of their ranges:
    the same steps, pairs and relabelling instants, the pocket monitor
    checking in Froude time). Asserted: the issue's 1e-6."""
    from sphimpact.workflow.campaign import froude_scaled
    sc, a = coarse
    lam = 40.0
    b = simulate(froude_scaled(sc, lam, "cfs", "cfs"))
    assert b.time.shape == a.time.shape
    assert np.max(np.abs(b.time * np.sqrt(lam) - a.time)) < 1e-12 * a.time[-1]
    assert b.extra_attrs["pocket_particles"] == a.extra_attrs["pocket_particles"]
    assert b.extra_attrs["pocket_closure_time"] * np.sqrt(lam) == pytest.approx(
        a.extra_attrs["pocket_closure_time"], rel=1e-12)
    wa, wb = a.probe_pressure - a.p0, (b.probe_pressure - b.p0) * lam
    assert np.max(np.abs(wa - wb)) < 1e-6 * np.max(np.abs(wa))
    k = a.phase_names.index("pocket")
    pa, pb = a.phase_pressure[k] - a.p0, (b.phase_pressure[k] - b.p0) * lam
    assert np.array_equal(np.isnan(pa), np.isnan(pb))
    assert np.nanmax(np.abs(pa - pb)) < 1e-6 * np.nanmax(np.abs(pa))
