"""Wave impact with an entrapped gas pocket at dx = 0.125 m, three pocket
oscillations (1.6 s; 6,144 particles, 11,916 steps, ~10 min on 2 idle cores):
the acceptance of the wave-impact issue (docs/METHOD.md §8.6). Slow: run with
``pytest -m slow``."""
import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
from sphimpact.io.store import to_dataset

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def run():
    sc = load_scene("wave_impact_2d", {"numerics.dx": 0.125})
    res = simulate(sc)
    return sc, res, to_dataset(res)


def test_pocket_compresses_and_expands_three_times_without_void(run):
    """Observed: pressure maxima 2.30, 1.72, 1.52, 1.38, 1.25 p0 at 0.137,
    0.562, 0.948, 1.272, 1.553 s; minima 0.85, 0.79, 0.78, 0.79 p0
    (the pocket expands below the ambient pressure); no void-flagged particle,
    filling ratio >= 0.83."""
    sc, res, ds = run
    s = sc.case.summary(ds, sc)
    assert res.status == "complete"
    assert s["pocket_peaks"] >= 3
    k = res.phase_names.index("pocket")
    p = res.phase_pressure[k]
    after = np.isfinite(p) & (res.time > s["pocket_t_max"])
    assert np.min(p[after]) < 0.9 * res.p0          # an expansion below p0
    assert s["void_particles_max"] == 0
    assert s["filling_min"] > 0.75
    gas = res.phase_mass[0] + res.phase_mass[k]
    assert np.max(np.abs(gas / gas[0] - 1)) < 1e-12
    assert np.max(np.abs(res.phase_mass[1] / res.phase_mass[1][0] - 1)) < 1e-13


def test_first_oscillation_against_the_pocket_model(run):
    """Observed: first peak +0.5 % of the model's, first period -5.0 %
    (0.425 s against 0.448 s). Asserted: the issue's 10 % on the period, 5 %
    on the peak."""
    sc, res, ds = run
    s = sc.case.summary(ds, sc)
    assert abs(s["p_max_error"]) < 0.05
    assert abs(s["period_error"]) < 0.10
