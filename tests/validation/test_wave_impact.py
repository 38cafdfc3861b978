"""Wave impact with an entrapped gas pocket at dx = 0.125 m, three pocket
oscillations (1.6 s; 6,144 particles, 11,911 steps, ~17 min on one core of
an idle machine, 25 min with two other runs): the acceptance of the
wave-impact issue (docs/METHOD.md §8.6). The scene is the campaign's
(campaigns/wave_impact.toml, air_dx0.125) with the walls' reflection
safeguard off: a particle carried behind a wall stops the run, so a complete
run shows that the wall standoff alone keeps every particle in front of the
walls. Slow: run with ``pytest -m slow``."""
import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
from sphimpact.io.store import to_dataset

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def run():
    sc = load_scene("wave_impact_2d", {"numerics.dx": 0.125, "output.snapshot_every": 0.02,
                                       "numerics.wall_reflection": False})
    res = simulate(sc)
    return sc, res, to_dataset(res)


def test_pocket_compresses_and_expands_three_times_without_void(run):
    """Observed (the campaign's CFS run, equal to scale 1 to 1e-8): pocket
    maxima 2.22, 1.71, 1.51, 1.37, 1.24 p0 at 0.137, 0.563, 0.948, 1.274,
    1.556 s; minima 0.85, 0.79, 0.78, 0.80 p0 (the pocket expands below the
    ambient pressure); no void-flagged particle, filling ratio >= 0.83, no
    particle behind a wall; energy never rises in a step (-38 % over 1.6 s)."""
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
    energy = ds["total_energy"].values
    assert np.max(np.diff(energy)) <= 1e-9 * abs(energy[0])


def test_first_oscillation_against_the_pocket_model(run):
    """Observed: first peak +5.2 % of the model's (2.22 against 2.11 p0),
    first period -4.9 % (0.425 s against 0.447 s). Asserted: the issue's
    10 % on the period; 8 % on the peak (the model starts from the pocket's
    measured state at closure, found 3 ms before the crest tip's arrival
    with the standoff, 7 ms after it before: +0.5 % then, docs/METHOD.md
    §8.6)."""
    sc, res, ds = run
    s = sc.case.summary(ds, sc)
    assert abs(s["p_max_error"]) < 0.08
    assert abs(s["period_error"]) < 0.10
