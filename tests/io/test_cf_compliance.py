"""Output files pass the IOOS compliance checker's CF-1.10 suite with no
error (the checker is in the test extra; skipped where it is not installed)."""
from __future__ import annotations

import json

import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
from sphimpact.io.store import write_run

runner = pytest.importorskip("compliance_checker.runner")
suite = pytest.importorskip("compliance_checker.suite")


@pytest.mark.parametrize("scene, overrides", [
    ("shock_tube_1d", []),
    ("falling_patch_2d", ["numerics.dx=0.25", "numerics.t_end=0.01",
                          "output.snapshot_every=0.005"]),
    # liquid only (gauge pressures, NaN void fraction) and the spring wall's columns
    ("dam_break_2d", ["numerics.dx=0.015", "numerics.t_end=0.01",
                      "output.snapshot_every=0.005"]),
    ("gas_column_1d", ["numerics.dx=0.5", "numerics.t_end=0.01", "wall.name=bottom",
                       "wall.mass=100", "wall.stiffness=1e6"]),
])
def test_run_file_is_cf_compliant(scene, overrides, tmp_path):
    path = write_run(simulate(load_scene(scene, overrides)), tmp_path / "run.nc")
    report = tmp_path / "report.json"
    suite.CheckSuite().load_all_available_checkers()
    ok, errors = runner.ComplianceChecker.run_checker(
        str(path), ["cf:1.10"], verbose=0, criteria="normal", output_filename=str(report),
        output_format="json")
    scored = json.loads(report.read_text())["cf:1.10"]
    high = [m for item in scored["high_priorities"] for m in item["msgs"]]
    medium = [m for item in scored["medium_priorities"] for m in item["msgs"]]
    assert not errors and high == [], high
    assert medium == [], medium          # the checker's warnings too
