"""1D gas column (docs/METHOD.md §8.1, Table 1 case R1) against the semi-analytic
closed-tube piston model (docs/METHOD.md §5, sphimpact.theory, tested alone).

The SPH liquid is compressible (c_l = 1500 m/s): its bottom pressure carries
acoustic ripples on top of the incompressible-piston curve, so the peak is
compared to 2 % (the issue's acceptance) and the ripple-free quantities
(mass, energy) much tighter.
"""
import numpy as np
import pytest

from sphimpact import theory
from sphimpact.engine.driver import simulate
from sphimpact.config.scene import load_scene


def _reference(scene):
    g = scene.data["geometry"]
    gas = scene.data["phases"]["gas"]
    return theory.gas_column_reference(
        g["gas_below"], g["liquid"], g["gas_above"], scene.data["phases"]["liquid"]["rho0"],
        gas["rho0"], gas["c0"], gas["gamma"], g=scene.data["scene"]["gravity"], top="closed")


def _first_peak(result):
    p = result.probe_pressure[0]
    k = int(np.argmax(p))
    return (p[k] - result.p0) / result.p0, result.time[k]


@pytest.fixture(scope="module")
def r1():
    scene = load_scene("gas_column_1d", ["numerics.t_end=1.0"])
    return scene, simulate(scene)


def test_r1_first_peak_matches_piston_model(r1):
    scene, res = r1
    ref = _reference(scene)
    peak, t_peak = _first_peak(res)
    ref_peak = (ref.p_peak - ref.p0) / ref.p0
    # acceptance: 2 % on the gauge peak and on its time (measured: -0.07 %, +0.3 %)
    assert peak == pytest.approx(ref_peak, rel=0.02)
    assert t_peak == pytest.approx(ref.t_peak, rel=0.02)
    # the whole first period follows the piston curve (acoustic ripples aside)
    sel = res.time < 2 * ref.t_peak
    gauge_sph = (res.probe_pressure[0][sel] - res.p0) / res.p0
    gauge_ref = (ref.pressure(res.time[sel]) - ref.p0) / ref.p0
    assert np.max(np.abs(gauge_sph - gauge_ref)) < 0.1 * ref_peak


def test_r1_impact_number_and_p0(r1):
    scene, res = r1
    # p0 = rho c^2 / gamma of the gas; S = rho_l g L / p0 with L = 8 m
    assert res.p0 == pytest.approx(1.0 * 300.0 ** 2 / 1.16, rel=1e-14)
    assert res.impact_number == pytest.approx(1000 * 9.81 * 8 / res.p0, rel=1e-14)
    assert round(res.impact_number, 2) == 1.01


def test_mass_per_phase_is_conserved_and_no_mass_crosses_interface(r1):
    _, res = r1
    m = res.phase_mass
    # pair mass fluxes are antisymmetric and vanish between phases: round-off only
    assert np.max(np.abs(m / m[:, :1] - 1.0)) < 1e-12
    # every particle keeps its phase
    assert (res.snapshots["phase"] == res.snapshots["phase"][0]).all()
    # the walls' reflection safeguard never acts (docs/METHOD.md §3.2)
    assert np.sum(res.columns["wall_reflections"][1]) == 0


def test_energy_never_rises(r1):
    """Riemann fluxes only dissipate: kinetic + potential + internal energy
    stays at or below its initial value (0.1 % of the energy exchanged)."""
    _, res = r1
    e = res.kinetic_energy + res.potential_energy + res.internal_energy
    scale = np.max(res.kinetic_energy)  # energy exchanged in the oscillation
    assert np.max(e - e[0]) < 1e-3 * scale


def test_particles_stay_ordered_and_inside_tube(r1):
    _, res = r1
    x = res.snapshots["x"]
    assert np.all(np.diff(x, axis=1) > 0)          # no particle overtakes another in 1D
    assert x.min() > 0.0 and x.max() < 15.0


def test_hydrostatic_column_stays_at_rest():
    """Started in hydrostatic equilibrium, the two-phase column stays at rest:
    target max |u| < 1 cm/s after 2 s (measured 0.8 mm/s). The gravity-aware
    (well-balanced) Riemann states make this hold at the interface and walls."""
    scene = load_scene("gas_column_1d", ["scene.init=hydrostatic", "numerics.t_end=2.0",
                                          "output.snapshot_every=0.5"])
    res = simulate(scene)
    assert np.max(np.abs(res.snapshots["u"])) < 0.01
    assert np.max(np.abs(res.phase_mass / res.phase_mass[:, :1] - 1)) < 1e-12


def test_convergence_over_resolutions():
    """Δx = 0.5, 0.25, 0.125, 0.0625 m: the time of the first peak converges
    monotonically to the piston model and the peak is within 2 % from
    Δx = 0.125 m on (coarser resolutions over-predict it by ~3.5 %)."""
    ref = None
    t_err, p_err = [], []
    for dx in (0.5, 0.25, 0.125, 0.0625):
        scene = load_scene("gas_column_1d", [f"numerics.dx={dx}", "numerics.t_end=0.8",
                                              "output.snapshot_every=0.8"])
        ref = ref or _reference(scene)
        peak, t_peak = _first_peak(simulate(scene))
        p_err.append(abs(peak / ((ref.p_peak - ref.p0) / ref.p0) - 1))
        t_err.append(abs(t_peak / ref.t_peak - 1))
    assert all(a > b for a, b in zip(t_err, t_err[1:])), t_err
    assert max(p_err[2:]) < 0.02, p_err
    assert p_err[-1] < p_err[0]
