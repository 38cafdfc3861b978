"""The conservation-and-energy section (report/health.py) on synthetic runs
whose errors and rises are known by construction."""
from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from sphimpact.report.health import RISE_TOL, run_health


def _run(mass, energy, effects="", **columns):
    ds = xr.Dataset({"phase_name": ("phase", np.array(["gas", "liquid", "pocket"])),
                     "phase_mass": (("phase", "time"), np.asarray(mass, float)),
                     "total_energy": ("time", np.asarray(energy, float))},
                    attrs={"effects": effects})
    for k, v in columns.items():
        ds[k] = ("time", np.asarray(v, float))
    return ds


def test_marker_mass_counts_with_its_parent_and_rises_above_round_off_are_counted():
    # gas relabelled into its pocket marker: gas alone changes by 40 %, gas +
    # pocket by 1e-13 (the error put in); the liquid by 2e-14
    mass = [[10.0, 8.0, 6.0], [1000.0, 1000.0 * (1 + 2e-14), 1000.0], [0.0, 2.0, 4.0 + 1e-12]]
    e0 = 1.0e6
    # rises of 3e-6 and 1e-7 of E0, one of 1e-12 (below RISE_TOL: round-off), falls elsewhere
    energy = e0 * np.array([1.0, 1.0 + 3e-6, 1.0 + 3e-6 - 1e-5, 1.0 - 7e-6 + 1e-12,
                            1.0 - 7e-6 + 1e-12 + 1e-7, 0.99])
    h = run_health(_run(np.hstack([mass, [[6.0] * 3, [1000.0] * 3, [4.0] * 3]]), energy),
                   {"pocket": "gas"})
    assert h["phase_mass_error"] == pytest.approx(1e-13, rel=1e-3)
    assert h["mass_error"] == pytest.approx(1e-12 / 1010.0, rel=1e-2)
    assert h["energy_rises"] == 2
    assert h["energy_rise_max"] == pytest.approx(3e-6, rel=1e-6)
    assert h["energy_rises_sum"] == pytest.approx(3.1e-6, rel=1e-6)
    assert h["energy_change"] == pytest.approx(-0.01, rel=1e-9)
    assert 1e-12 < RISE_TOL
    # without the marker map the gas alone is checked: the relabelling shows as 40 %
    assert run_health(_run(mass, energy[:3]), {})["phase_mass_error"] == pytest.approx(0.4)


def test_work_given_to_a_structure_is_not_a_loss_and_a_driven_wall_is_not_checked():
    # the fluid hands 5 J to a panel and gets 3 J back: fluid + work is constant
    energy = [100.0, 95.0, 98.0]
    work = [0.0, 5.0, 2.0]
    h = run_health(_run([[1.0] * 3] * 3, energy, panel_work=work), {})
    assert h["energy_rises"] == 0 and h["energy_change"] == 0.0
    bare = run_health(_run([[1.0] * 3] * 3, energy), {})
    assert bare["energy_rises"] == 1 and bare["energy_rise_max"] == pytest.approx(0.03)
    driven = run_health(_run([[1.0] * 3] * 3, energy, effects="gravity,wall_motion"), {})
    assert np.isnan(driven["energy_rises"]) and driven["mass_error"] == 0.0
