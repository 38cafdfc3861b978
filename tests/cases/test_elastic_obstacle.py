"""The dam break against an elastic obstacle (docs/METHOD.md §3.10, §8.8;
Walhorn et al. 2005), coarse: the coupled run conserves mass, never creates
energy (fluid + structure), the structure's energy is the fluid's work on it,
and the tip's first peak lies in the band of the published computations."""
import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
from sphimpact.errors import InputError
from sphimpact.validation import published, source_note

# column 0.144 x 0.288 m (24 x 48 particles at dx = 6 mm, 2 across the obstacle)
COARSE = ["numerics.dx=0.006", "geometry.column_width=0.144", "geometry.column_height=0.288",
          "numerics.t_end=0.3", "output.snapshot_every=0.05"]


@pytest.fixture(scope="module")
def run():
    scene = load_scene("elastic_obstacle_2d", COARSE)
    res = simulate(scene)
    cols = {k: np.asarray(v[1]) for k, v in res.columns.items()}
    return scene, res, cols


def test_liquid_and_structure_only(run):
    """The effects the scene calls for and nothing else: no gas, no interface."""
    _, res, _ = run
    assert res.effects == ["gravity", "walls", "muscl", "structure"]


def test_obstacle_at_rest_until_the_surge_arrives(run):
    """Before the front reaches x = 0.292 m (t ~ 0.14 s) no fluid particle is
    within a support of the obstacle: it does not move (exactly: 1e-12 m)."""
    _, res, cols = run
    early = res.time < 0.1
    assert np.abs(cols["structure_dx"][early]).max() < 1e-12
    assert np.abs(cols["structure_force_x"][early]).max() == 0.0


def test_energy_of_fluid_and_structure_never_rises(run):
    """Mass to round-off; fluid (kinetic + potential + internal) plus structure
    (kinetic + strain) energy never rises (1e-12 of it per step: the Riemann
    fluxes and RK4 only dissipate; measured: it falls at every step); the
    structure's energy is the work the fluid did on it, never above it (RK4's
    dissipation; 1e-12 of the peak work for round-off) and within 1e-5 of the
    peak work (measured 1e-7 at this step)."""
    _, res, cols = run
    assert np.max(np.abs(res.phase_mass / res.phase_mass[:, :1] - 1.0)) < 1e-12
    es = cols["structure_kinetic"] + cols["structure_strain"]
    total = res.kinetic_energy + res.potential_energy + res.internal_energy + es
    assert np.max(np.diff(total)) <= 1e-12 * abs(total[0])
    work = cols["structure_work"]
    wmax = work.max()
    assert wmax > 0.1                                  # (J/m: the obstacle was loaded)
    assert np.min(work - es) >= -1e-12 * wmax
    assert np.max(np.abs(work - es)) < 1e-5 * wmax


def test_tip_peak_in_the_band_of_the_published_results(run):
    """The top-left corner's first peak against Meduri et al. (49.1 mm at
    0.235 s) and Ryzhakov et al. (41.0 mm at 0.235 s): within their band
    widened by 15 % (this coarse run: 2 particles across the obstacle,
    measured 48.0 mm at 0.226 s; the campaign's dx = 3.65 and 1.8 mm runs are
    in docs/METHOD.md §8.8), its time within 0.02 s of theirs."""
    scene, res, cols = run
    t, tip = res.time, cols["structure_dx"]
    k = int(np.argmax(tip))
    cmp = scene.case.tip_comparison(t, tip)
    lo = min(m["peak"] for m in cmp.values())
    hi = max(m["peak"] for m in cmp.values())
    assert 0.85 * lo <= tip[k] <= 1.15 * hi
    assert abs(t[k] - cmp["meduri_2017"]["peak_time"]) < 0.02


def test_published_tip_curves():
    """The two digitised curves: times increasing, the first peak 41-49 mm
    near 0.235 s, a source note naming the paper."""
    for name, peak in (("meduri_2017", 0.0491), ("ryzhakov_2010", 0.0410)):
        d = published("elastic_obstacle_2d", name)
        assert np.all(np.diff(d["t"]) > 0) and d["t"][-1] > 0.99
        assert d["dx"].max() == pytest.approx(peak, abs=1e-4)
        assert abs(d["t"][np.argmax(d["dx"])] - 0.235) < 0.001
    assert "Meduri" in source_note("elastic_obstacle_2d", "meduri_2017")
    assert "Ryzhakov" in source_note("elastic_obstacle_2d", "ryzhakov_2010")


@pytest.mark.parametrize("kind, sets, field", [
    ("dam_break_2d", ["structure.thickness=0.01"], "structure"),
    ("elastic_obstacle_2d", ["numerics.renormalization=true"], "numerics.renormalization"),
    ("elastic_obstacle_2d", ["numerics.shifting=true"], "numerics.shifting"),
    ("elastic_obstacle_2d", ["numerics.dx=0.0073"], "numerics.dx"),
    ("elastic_obstacle_2d", ["geometry.obstacle_x=0.1"], "geometry.obstacle_x"),
    ("elastic_obstacle_2d", ["structure.elements=2.5"], "structure.elements"),
    ("elastic_obstacle_2d", ["structure.youngs_modulus=-1"], "structure.youngs_modulus"),
])
def test_bad_structure_inputs_name_the_field(kind, sets, field):
    with pytest.raises(InputError) as e:
        load_scene(kind, sets)
    assert e.value.field == field
