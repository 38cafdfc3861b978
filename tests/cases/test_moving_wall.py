"""Moving walls in runs (the ``wall_motion`` effect, docs/METHOD.md §3.5):

* Galilean invariance: a wall moving at V into gas at rest is, in the wall's
  frame, the gas moving at -V onto a fixed wall (the same run to round-off);
* the impulsively started piston against the exact barotropic Riemann
  solution (physics/riemann.py exact_star), in 1D and as a plane wave in 2D
  (gas_pocket_2d's tank side, with its corner and the symmetry plane);
* the 1D gas column with its bottom wall moving up at constant speed
  against the moving-wall piston ODE (sphimpact.theory.moving_wall_piston,
  tested alone in tests/physics/test_wall_motion.py), with the energy
  balance: the energy of the fluids grows by the wall's work, less the
  schemes' dissipation.
"""
import numpy as np
import pytest

from sphimpact import theory
from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
from sphimpact.physics.riemann import exact_star

GAS = {"eos": "perfect_gas", "rho0": 1.0, "c0": 300.0, "gamma": 1.16}
P0 = 300.0 ** 2 / 1.16
V = 5.0
T_END = 0.004       # the shock (~305 m/s) crosses 1.2 m of the 2 m half tube


def _tube(u, motion=None):
    data = {"scene": {"kind": "shock_tube_1d"}, "phases": {"gas": GAS, "gas2": dict(GAS)},
            "left": {"phase": "gas", "p": P0, "u": u}, "right": {"phase": "gas2", "p": P0, "u": u},
            "geometry": {"length": 4.0, "interface": 2.0, "walls": True},
            "numerics": {"dx": 0.0625, "t_end": T_END}, "output": {"snapshot_every": T_END}}
    if motion:
        data["wall_motion"] = motion
    return load_scene(data)


def _last(res):
    s = {k: v[-1] for k, v in res.snapshots.items()}
    order = np.argsort(s["x"])
    return {k: v[order] for k, v in s.items()}


@pytest.fixture(scope="module")
def piston_1d():
    fixed = simulate(_tube(-V))
    moving = simulate(_tube(0.0, {"law": "constant", "wall": "left", "velocity": V}))
    return fixed, moving


def test_moving_wall_is_the_fixed_wall_in_its_frame(piston_1d):
    fixed, moving = piston_1d
    a, b = _last(fixed), _last(moving)
    near = slice(0, 30)     # the left half: the right wall differs (fixed vs a retreating flow)
    # positions in the wall frame, velocities relative to the wall: the same
    # pairs and fluxes, summed in another frame (observed: 1e-7 m, 0.09 Pa,
    # 6e-4 m/s where the right end's expansion arrives, 1e-6 of the jump)
    assert np.max(np.abs(a["x"][near] - (b["x"][near] - V * T_END))) < 1e-6
    assert np.max(np.abs(a["p"][near] - b["p"][near])) < 0.5
    assert np.max(np.abs(a["u"][near] + V - b["u"][near])) < 5e-3
    # the bottom probe sits on the moving wall: it reads what the fixed wall's does
    assert moving.probe_pressure[0, -1] == pytest.approx(fixed.probe_pressure[0, -1], rel=1e-9)


def test_piston_plateau_is_the_exact_riemann_state(piston_1d):
    _, moving = piston_1d
    s = _last(moving)
    pstar = exact_star(1.0, V, 1.0, -V, 1.0, 300.0, 1.16, P0, 1.0, 300.0, 1.16, P0)[0]
    jump = pstar - P0                     # 1513.6 Pa (acoustic rho c V: 1500 Pa)
    wall = V * T_END
    shock = wall + (pstar - P0) / (1.0 * V) * T_END   # mass balance: rho0 W = rho* (W - V)
    plateau = (s["x"] > wall + 3 * 0.0625) & (s["x"] < shock - 4 * 0.0625)
    assert plateau.sum() > 8
    # MUSCL plateau behind a captured shock (observed mean +0.7 % of the jump,
    # spread 0.3 %) and the start-up error at the wall (observed -0.7 %)
    assert np.mean(s["p"][plateau]) == pytest.approx(pstar, abs=0.02 * jump)
    assert np.std(s["p"][plateau]) < 0.02 * jump
    assert np.mean(s["u"][plateau]) == pytest.approx(V, rel=0.02)
    assert moving.probe_pressure[0, -1] == pytest.approx(pstar, abs=0.02 * jump)
    # the wall's displacement and velocity are recorded every step (from t = 0)
    disp = moving.columns["wall_displacement"][1]
    assert np.max(np.abs(disp - V * moving.time)) < 1e-13
    assert np.max(np.abs(moving.columns["wall_velocity"][1] - V)) < 1e-12
    # mass exactly conserved, no particle left behind the wall
    assert np.max(np.abs(moving.phase_mass / moving.phase_mass[:, :1] - 1)) < 1e-13
    assert s["x"].min() > wall
    # the void fraction is measured against the shrinking tube, 4 m - V t
    # (observed 3e-7; against the tube at rest it would be V t / 4 m = 0.5 %)
    assert np.nanmax(np.abs(moving.void_fraction)) < 1e-5


def test_piston_plane_wave_in_2d():
    """The tank side x = L/2 of the gas pocket (all at p0) moving in at 10 m/s:
    a plane shock in the gas, uniform along the wall, from the corner with
    the tank top to the symmetry plane y = 0."""
    p0 = 1.2 * 343.0 ** 2 / 1.4
    V2, t_end = 10.0, 0.008
    sc = load_scene("gas_pocket_2d", {"numerics.t_end": t_end, "numerics.dx": 0.25,
                                      "pocket.pressure": p0, "wall_motion.law": "constant",
                                      "wall_motion.wall": "right", "wall_motion.velocity": V2,
                                      "output.snapshot_every": t_end})
    res = simulate(sc)
    s = _last(res)
    pstar = exact_star(1.2, V2, 1.2, -V2, 1.2, 343.0, 1.4, p0, 1.2, 343.0, 1.4, p0)[0]
    jump = pstar - p0                         # 4188 Pa
    plateau = (s["x"] > 8.0) & (s["x"] < 9.5)  # wall at 9.92 m, shock at ~7.2 m
    # observed: mean +0.7 % of the jump, spread 0.5 %, bands along y within 0.4 %
    assert np.mean(s["p"][plateau]) == pytest.approx(pstar, abs=0.02 * jump)
    assert np.std(s["p"][plateau]) < 0.02 * jump
    bands = [np.mean(s["p"][plateau & (s["y"] > y0) & (s["y"] < y0 + 1.0)]) for y0 in (0, 4, 9)]
    assert max(bands) - min(bands) < 0.01 * jump
    assert np.mean(s["u"][plateau]) == pytest.approx(-V2, rel=0.02)
    assert np.max(np.abs(s["v"][plateau])) < 0.02 * V2
    # the tank-wall probe moved with the wall (observed -3 % of the jump: the
    # start-up error next to an impulsively started wall)
    assert res.probe_pressure[1, -1] == pytest.approx(pstar, abs=0.06 * jump)
    assert s["x"].max() < 10.0 - V2 * t_end
    assert np.max(np.abs(res.phase_mass / res.phase_mass[:, :1] - 1)) < 1e-13


@pytest.fixture(scope="module")
def column():
    sc = load_scene("gas_column_1d", {"numerics.t_end": 1.0, "wall_motion.law": "constant",
                                      "wall_motion.wall": "bottom", "wall_motion.velocity": 1.0})
    return sc, simulate(sc)


def test_gas_column_with_a_rising_bottom_follows_the_piston_ode(column):
    sc, res = column
    X, pb = theory.moving_wall_piston(res.time, 2.0, 8.0, 5.0, 1000.0, res.p0, 1.16,
                                      lambda t: 1.0 * t)
    ps = res.probe_pressure[0]
    k, kr = int(np.argmax(ps)), int(np.argmax(pb))
    peak, ref_peak = (ps[k] - res.p0) / res.p0, (pb[kr] - res.p0) / res.p0
    # the acceptance of the fixed-wall column (2 %; observed -0.6 % and +0.3 %):
    # the wall's motion raises the peak by 15 % (2.94 -> 3.38 p0)
    assert ref_peak > 1.1 * 2.9416
    assert peak == pytest.approx(ref_peak, rel=0.02)
    assert res.time[k] == pytest.approx(res.time[kr], rel=0.02)
    # the whole trace (liquid acoustics aside; observed 1.1 % of the peak)
    assert np.max(np.abs(ps - pb)) < 0.03 * (pb[kr] - res.p0)


def test_gas_column_energy_grows_by_the_wall_work(column):
    """E(t) - E(0) = W(t) - D(t): W = integral of p_wall V dt (per unit area)
    is the wall's work, D >= 0 the Riemann fluxes' dissipation."""
    sc, res = column
    t = res.time
    e = res.kinetic_energy + res.potential_energy + res.internal_energy
    work = np.concatenate(([0.0], np.cumsum(0.5 * (res.probe_pressure[0][1:]
                                                   + res.probe_pressure[0][:-1]) * np.diff(t))))
    gain = e - e[0]
    # the probe is the Shepard pressure at the wall, not the wall flux's p*; the
    # balance closes to 0.11 % of the work done (observed), and the fluids never
    # gain more than the work (observed 5e-7 of it: the probe's round-off in time)
    scale = np.max(np.abs(work))
    assert np.max(gain - work) < 1e-4 * scale
    assert np.max(np.abs(gain - work)) < 5e-3 * scale
    # the void fraction against the shrinking tube (15 m - V t): observed 4.5e-4
    # (against the tube at rest it would reach V t_end / 15 m = 6.7 %)
    assert np.nanmax(np.abs(res.void_fraction)) < 2e-3
