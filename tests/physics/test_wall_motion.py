"""Moving-wall laws (physics/wall_motion.py) and their scene keys, alone:
the compiled Hermite evaluation against the analytic laws and scipy, the
validation of the ``wall_motion`` keys, the table file, Froude scaling, and
the moving-wall piston ODE (sphimpact.theory) against its limits."""
import math

import numpy as np
import pytest

from sphimpact import theory
from sphimpact.config.scene import load_scene
from sphimpact.errors import InputError
from sphimpact.physics.wall_motion import SINE_KNOTS, displacement, motion_at, motion_knots

LAW_KEYS = {"velocity": 0.0, "ramp_time": 1.0, "amplitude": 0.0, "period": 1.0, "start": 0.0}


def _compiled(knots, tau):
    t, s, v, period = knots
    out = np.array([motion_at(t, s, v, t.size, period, float(x)) for x in tau])
    return out[:, 0], out[:, 1]


def _knots(**keys):
    return motion_knots({**LAW_KEYS, **keys}, 2.0)


TAU = np.concatenate(([-0.5, 0.0, 0.3, 0.3 + 1e-12], np.linspace(-0.1, 3.7, 397)))


def test_constant_velocity_is_exact_and_at_rest_before_its_start():
    kn = _knots(law="constant", velocity=-2.5, start=0.3)
    s, v = _compiled(kn, TAU)
    exact_s = np.where(TAU < 0.3, 0.0, -2.5 * (TAU - 0.3))
    exact_v = np.where(TAU < 0.3, 0.0, -2.5)
    # one cubic segment reproduces a straight line: round-off only
    assert np.max(np.abs(s - exact_s)) < 1e-13
    assert np.max(np.abs(v - exact_v)) < 1e-13


def test_ramp_is_exact_quadratic_then_linear():
    V, tr, t0 = 4.0, 0.2, 0.1
    kn = _knots(law="ramp", velocity=V, ramp_time=tr, start=t0)
    s, v = _compiled(kn, TAU)
    a = np.clip(TAU - t0, 0.0, None)
    exact_s = np.where(a < tr, 0.5 * V * a * a / tr, V * (a - 0.5 * tr))
    exact_v = np.where(a < tr, V * a / tr, V)
    # a cubic Hermite segment with the exact end values and slopes of a
    # quadratic is that quadratic: round-off only
    assert np.max(np.abs(s - exact_s)) < 1e-13
    assert np.max(np.abs(v - exact_v)) < 1e-12


def test_sinusoid_to_a_billionth_of_its_amplitude_and_periodic():
    A, T = 0.3, 0.07
    kn = _knots(law="sinusoid", amplitude=A, period=T)
    assert kn[0].size == SINE_KNOTS + 1 and kn[3] == T
    tau = np.linspace(0.0, 3.0, 20011)
    s, v = _compiled(kn, tau)
    om = 2 * math.pi / T
    # cubic Hermite error bound h^4 max|s''''| / 384 with h = T/512: 9.6e-10 A
    # (observed 5.9e-11 A); the velocity's error is O(h^3): observed 1.5e-8 A om
    assert np.max(np.abs(s - A * np.sin(om * tau))) < 1e-9 * A
    assert np.max(np.abs(v - A * om * np.cos(om * tau))) < 2e-7 * A * om


def test_table_is_pchip_and_stops_at_its_end():
    from scipy.interpolate import PchipInterpolator
    t = [0.0, 0.1, 0.25, 0.4, 0.6]
    d = [0.0, 0.02, 0.08, 0.09, 0.09]
    kn = _knots(law="table", times=t, displacements=d)
    tau = np.linspace(0.0, 0.6, 301)
    s, v = _compiled(kn, tau)
    ref = PchipInterpolator(t, d)
    # the same piecewise cubic (PCHIP slopes at the knots): round-off only
    assert np.max(np.abs(s - ref(tau))) < 1e-14
    assert np.max(np.abs(v - ref.derivative()(tau))) < 1e-12
    after = _compiled(kn, np.array([0.7, 5.0]))
    assert np.allclose(after[0], 0.09, rtol=0, atol=1e-15) and np.all(after[1] == 0.0)


@pytest.mark.parametrize("keys", [dict(law="constant", velocity=1.5, start=0.2),
                                  dict(law="ramp", velocity=-3.0, ramp_time=0.4),
                                  dict(law="sinusoid", amplitude=0.1, period=0.3, start=0.05),
                                  dict(law="table", times=[0.0, 0.5, 1.0],
                                       displacements=[0.0, 0.1, -0.2])])
def test_numpy_and_compiled_curves_agree(keys):
    """displacement() (numpy, used for the void fraction's domain and the
    outputs) is the curve the stepper evaluates (motion_at)."""
    kn = _knots(**keys)
    s, v = _compiled(kn, TAU)
    s2, v2 = displacement(kn, TAU)
    assert np.max(np.abs(s - s2)) < 1e-12
    assert np.max(np.abs(v - v2)) < 1e-9


# ------------------------------------------------------------ scene keys

def _scene(**wm):
    return load_scene("gas_column_1d", {f"wall_motion.{k}": v for k, v in wm.items()})


def test_effect_implied_only_by_a_law():
    assert "wall_motion" not in load_scene("gas_column_1d").implied_effects()
    sc = _scene(law="constant", wall="bottom", velocity=1.0)
    assert "wall_motion" in sc.implied_effects()
    # the key is optional: scenes without it keep their content hash
    assert "wall_motion" not in load_scene("gas_column_1d").data


@pytest.mark.parametrize("wm, field, words", [
    (dict(law="constant", wall="floor", velocity=1.0), "wall_motion.wall", "bottom, top"),
    (dict(law="constant", velocity=1.0), "wall_motion.wall", "missing"),
    (dict(law="constant", wall="bottom"), "wall_motion.velocity", "missing"),
    (dict(law="constant", wall="bottom", velocity=1.0, amplitude=0.1), "wall_motion.amplitude",
     "not used"),
    (dict(law="ramp", wall="bottom", velocity=1.0, ramp_time=-1.0), "wall_motion.ramp_time",
     "positive"),
    (dict(law="sinusoid", wall="bottom", amplitude="1 cm", period=1.0), "wall_motion.amplitude",
     "in m"),
    (dict(law="table", wall="bottom", times=[0.0, 0.2, 0.1], displacements=[0.0, 0.1, 0.2]),
     "wall_motion.times", "increase"),
    (dict(law="table", wall="bottom", times=[0.0, 0.2], displacements=[0.1, 0.2]),
     "wall_motion.displacements", "start at 0"),
    (dict(law="table", wall="bottom", times=[0.0, 0.2], displacements=[0.0]),
     "wall_motion.displacements", "one value per time"),
    (dict(law="piston", wall="bottom"), "wall_motion.law", "constant"),
    (dict(velocity=1.0), "wall_motion.velocity", "no effect"),
])
def test_bad_wall_motion_names_the_field(wm, field, words):
    with pytest.raises(InputError) as e:
        _scene(**wm)
    assert e.value.field == field
    assert words in str(e.value)


def test_wall_motion_needs_the_walls_effect():
    from sphimpact.engine.assembly import active_effects
    sc = load_scene("gas_column_1d", {"wall_motion.law": "constant", "wall_motion.wall": "bottom",
                                      "wall_motion.velocity": 1.0, "effects.disable": ["walls"]})
    with pytest.raises(InputError) as e:
        active_effects(sc, sc.case.build(sc))
    assert e.value.field == "wall_motion.law"


def test_table_file_is_read_into_the_scene(tmp_path):
    """A table file becomes the scene's times and displacements: the run id
    (content hash) follows the file's content, not its name."""
    f = tmp_path / "motion.csv"
    f.write_text("time_s, displacement_m\n0.0, 0.0\n0.1, 0.01  # start\n\n0.3, 0.05\n")
    scene_file = tmp_path / "moving.toml"
    scene_file.write_text('[scene]\nkind = "gas_column_1d"\n[wall_motion]\nlaw = "table"\n'
                          'wall = "bottom"\nfile = "motion.csv"\n')
    sc = load_scene(scene_file)
    assert sc.data["wall_motion"]["times"] == [0.0, 0.1, 0.3]
    assert sc.data["wall_motion"]["displacements"] == [0.0, 0.01, 0.05]
    assert "file" not in sc.data["wall_motion"]
    h1 = sc.content_hash()
    f.write_text("0.0 0.0\n0.1 0.02\n0.3 0.05\n")
    assert load_scene(scene_file).content_hash() != h1
    f.write_text("0.0 0.0\n0.1 oops\n")
    with pytest.raises(InputError) as e:
        load_scene(scene_file)
    assert e.value.field == "wall_motion.file" and "line 2" in str(e.value)
    f.unlink()
    with pytest.raises(InputError) as e:
        load_scene(scene_file)
    assert e.value.field == "wall_motion.file"


def test_froude_scaling_scales_the_motion():
    """Velocities and times / sqrt(lambda), lengths / lambda (both laws)."""
    from sphimpact.workflow.campaign import froude_scaled
    sc = _scene(law="table", wall="bottom", times=[0.0, 0.4], displacements=[0.0, 0.8])
    ms = froude_scaled(sc, 40.0, "pfs", "ms")
    assert ms.data["wall_motion"]["times"] == pytest.approx([0.0, 0.4 / math.sqrt(40)])
    assert ms.data["wall_motion"]["displacements"] == pytest.approx([0.0, 0.02])
    sc = _scene(law="ramp", wall="bottom", velocity=2.0, ramp_time=0.1)
    ms = froude_scaled(sc, 40.0, "cfs", "ms")
    assert ms.data["wall_motion"]["velocity"] == pytest.approx(2.0 / math.sqrt(40))
    assert ms.data["wall_motion"]["ramp_time"] == pytest.approx(0.1 / math.sqrt(40))


# ------------------------------------------------------------ the piston ODE

P0 = 300.0 ** 2 / 1.16


def test_moving_wall_piston_without_motion_is_the_piston_model():
    t = np.linspace(0.0, 1.5, 301)
    X, pb = theory.moving_wall_piston(t, 2.0, 8.0, 5.0, 1000.0, P0, 1.16, lambda tt: 0.0)
    ref = theory.piston_bottom_pressure(t, 2.0, 8.0, 5.0, 1000.0, P0, 1.16)
    # two DOP853 solutions at rtol 1e-10 of the same ODE (dimensional / dimensionless)
    assert np.max(np.abs(pb / ref - 1.0)) < 1e-8


def test_moving_wall_piston_linear_limit():
    """No gravity, a slow wall at constant V: the linearised system is a
    forced oscillator, x'' + w^2 x = (k1/M) V t with k1 = gamma p0 / H1,
    k = k1 + gamma p0 / H2, w^2 = k/M, hence x = (k1/k) V (t - sin(w t)/w) and
    p_b - p0 = k1 (V t - x)."""
    H1, L, H2, rho, V, g = 2.0, 8.0, 5.0, 1000.0, 1e-3, 1.16
    t = np.linspace(0.0, 2.0, 401)
    X, pb = theory.moving_wall_piston(t, H1, L, H2, rho, P0, g, lambda tt: V * tt, g=0.0)
    k1, k = g * P0 / H1, g * P0 * (1 / H1 + 1 / H2)
    w = math.sqrt(k / (rho * L))
    x = (k1 / k) * V * (t - np.sin(w * t) / w)
    gauge = k1 * (V * t - x)
    # second-order terms: relative size (V t / H1) ~ 1e-3 of the gauge
    # (observed 1.2e-4 in X, 6.6e-4 in the gauge)
    assert np.max(np.abs(X - H1 - x)) < 2e-3 * np.max(np.abs(x))
    assert np.max(np.abs(pb - P0 - gauge)) < 2e-3 * np.max(np.abs(gauge))


def test_campaign_sweeps_a_wall_motion_axis_and_froude_scales_it():
    """A calculation matrix over the piston speed, with PFS model-scale runs:
    one run (content-hash id) per speed and law, the speed scaled by
    1/sqrt(40) at model scale."""
    from sphimpact.workflow.campaign import expand
    doc = {"campaign": {"name": "piston", "base": "gas_column_1d"},
           "defaults": {"wall_motion.law": "constant", "wall_motion.wall": "bottom",
                        "wall_motion.velocity": 1.0},
           "case": [{"name": "P"}],
           "axis": [{"key": "wall_motion.velocity", "label": "V", "values": [0.5, 1.0]}],
           "scaling": {"ratio": 40, "laws": ["pfs"], "names": {"pfs": "PFS{index}"}}}
    camp = expand(doc)
    assert len({r.run_id for r in camp.runs}) == len(camp.runs) == 4
    root = math.sqrt(40)
    for law, factor in (("none", 1.0), ("pfs", 1.0 / root)):
        speeds = sorted(r.scene.get("wall_motion.velocity") for r in camp.runs if r.law == law)
        assert speeds == pytest.approx([0.5 * factor, 1.0 * factor], rel=1e-14)
    for r in camp.runs:
        assert "wall_motion" in r.scene.implied_effects()
