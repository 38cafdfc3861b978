"""The gas-pocket report's convergence section (report/gas_pocket.py) on runs
whose summaries are given: the remedy each scene uses, one panel per pocket
pressure, the table and its CSV in the order (pressure, remedy, dx), the
cycle columns and the worst errors as the summaries have them."""
from __future__ import annotations

import numpy as np
import pandas as pd

from sphimpact.config.scene import load_scene
from sphimpact.report.builder import RunData, Sweep
from sphimpact.report.common import _Figures
from sphimpact.report.gas_pocket import remedy, section_pocket_convergence

P0 = 100842.0


def _run(name, dx, pressure, extra, worst):
    sc = load_scene("gas_pocket_2d", {"numerics.dx": dx, "pocket.pressure": pressure, **extra})
    summary = {"cycles": 3, "R_max_error_worst": worst, "p_pocket_min_error_worst": 3 * worst,
               "period_error_worst": worst / 10, "cycle1_R_max_error": worst / 3}
    run = RunData(row={"case": name}, scene=sc, time=np.zeros(1), pressure=np.zeros(1), p0=P0,
                  scale=1.0, law="none")
    run.cache["pocket"] = {"summary": summary}
    return run


def test_remedy_names_the_liquid_keys():
    assert remedy(load_scene("gas_pocket_2d")) == "none"
    assert remedy(load_scene("gas_pocket_2d", {"phases.liquid.p_cavitation": 2339.0})) == \
        "cavitation floor"
    both = {"phases.liquid.p_cavitation": 2339.0, "phases.liquid.dissipation_limiter": 3.0}
    assert remedy(load_scene("gas_pocket_2d", both)) == "cavitation floor + low dissipation"


def test_convergence_section_table_and_figure(tmp_path):
    ld = {"phases.liquid.dissipation_limiter": 3.0}
    runs = [_run("p2_ld_dx0.25", 0.25, 2 * P0, ld, -0.04),
            _run("p2_dx0.25", 0.25, 2 * P0, {}, -0.11),
            _run("p2_dx0.125", 0.125, 2 * P0, {}, -0.05),
            _run("p10_dx0.25", 0.25, 10 * P0, {}, -0.2)]
    sweep = Sweep(path=tmp_path, label="gp", index=pd.DataFrame(), axes=[], runs=runs)
    figs = _Figures(tmp_path / "out", "gp")
    html = section_pocket_convergence(sweep, runs, figs)
    assert "pocket_convergence.png" in html and (figs.dir / "pocket_convergence.png").exists()
    table = pd.read_csv(figs.dir / "pocket_convergence.csv")
    assert list(zip(table["pocket_p0"], table["remedy"], table["dx_m"])) == [
        (2.0, "low dissipation", 0.25), (2.0, "none", 0.125), (2.0, "none", 0.25),
        (10.0, "none", 0.25)]
    assert np.allclose(table["R_max_error_worst"], [-0.04, -0.05, -0.11, -0.2])
    assert np.allclose(table["cycle1_R_max_error"], [-0.04 / 3, -0.05 / 3, -0.11 / 3, -0.2 / 3])
    # runs without a complete cycle give no section
    for r in runs:
        r.cache["pocket"]["summary"] = {"cycles": 0}
    assert section_pocket_convergence(sweep, runs, figs) is None


def test_shape_section_table_and_figure(tmp_path):
    from sphimpact.report.gas_pocket import section_pocket_shape
    runs = [_run("p2_dx0.25", 0.25, 2 * P0, {}, -0.11), _run("p10_dx0.25", 0.25, 10 * P0, {}, -0.2)]
    for k, r in enumerate(runs):
        r.cache["pocket"]["ref"] = r.scene.case.reference_model(r.scene)
        r.cache["pocket"]["pocket_radius"] = np.ones(2)
        r.cache["pocket"]["summary"].update(shape_initial=0.05, shape_initial_mode=16,
                                            cycle1_shape_max=0.1 * (k + 1), cycle1_shape_mode=8)
        r.cache["shape"] = (np.array([0.0, 0.5, 1.0]), np.array([0.05, 0.1, 2.0]))
    sweep = Sweep(path=tmp_path, label="gp", index=pd.DataFrame(), axes=[], runs=runs)
    figs = _Figures(tmp_path / "out", "gp")
    html = section_pocket_shape(sweep, runs, figs)
    assert "pocket_shape.png" in html and (figs.dir / "pocket_shape.png").exists()
    table = pd.read_csv(figs.dir / "pocket_shape.csv")
    assert list(table["case"]) == ["p2_dx0.25", "p10_dx0.25"]
    assert np.allclose(table["cycle1_shape_max"], [0.1, 0.2])
    assert list(table["cycle1_shape_mode"]) == [8, 8]
    # runs without snapshots give no section
    for r in runs:
        r.cache["shape"] = None
    assert section_pocket_shape(sweep, runs, figs) is None
