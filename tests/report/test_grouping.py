"""Which runs a report puts in one convergence series (report/common.py
_convergence_groups): runs that differ only by dx. A per-phase scheme choice
(RunData.NUMERICAL_PHASE_KEYS: phases.<name>.wall_muscl, max_mass_ratio,
dissipation_limiter) is numerics, not physics, and still splits two series —
the wave panel's MUSCL-wall runs with and without the gas's walls first order
(campaigns/wave_panel.toml "_wt" and "_wl") at the same spacings are two
series, not one with two runs per dx."""
from __future__ import annotations

import numpy as np

from sphimpact.config.scene import load_scene
from sphimpact.report.builder import RunData
from sphimpact.report.common import _convergence_groups

WT = {"numerics.wall_muscl": True, "numerics.wall_approach_upwind": True}
EFFECTS = "gravity,walls,interface,muscl,renormalization,shifting,wall_muscl"


def _run(name, kind, dx, extra):
    sc = load_scene(kind, {"numerics.dx": dx, **extra})
    return RunData(row={"case": name, "base_case": kind, "effects": EFFECTS}, scene=sc,
                   time=np.zeros(1), pressure=np.zeros(1), p0=1e5, scale=1.0, law="none")


def test_per_phase_scheme_choice_splits_series_not_physics():
    runs = [_run(f"{tag}_dx{dx}", "wave_impact_2d", dx, {**WT, **extra})
            for tag, extra in (("wt", {}), ("wl", {"phases.gas.wall_muscl": False}))
            for dx in (0.1, 0.08)]
    assert runs[0].physics() == runs[2].physics()          # the same physics
    assert runs[0].numerics() != runs[2].numerics()        # another scheme
    groups = _convergence_groups(runs)
    assert sorted([r.name for r in g] for g in groups) == [["wl_dx0.1", "wl_dx0.08"],
                                                           ["wt_dx0.1", "wt_dx0.08"]]


def test_dissipation_limiter_is_numerics():
    a = _run("a", "gas_pocket_2d", 0.25, {})
    b = _run("b", "gas_pocket_2d", 0.25, {"phases.liquid.dissipation_limiter": 3.0})
    c = _run("c", "gas_pocket_2d", 0.25, {"phases.liquid.p_cavitation": 2339.0})
    assert a.physics() == b.physics() and a.numerics() != b.numerics()
    assert a.physics() != c.physics()                      # a cavitation floor is physics


def _box(dxs, x_hi, y_hi):
    n = len(dxs)
    return {"refine.dx": list(dxs), "refine.x_lo": [0.0] * n, "refine.x_hi": list(x_hi),
            "refine.y_lo": [0.0] * n, "refine.y_hi": list(y_hi)}


def test_graded_lattices_form_a_series_by_their_finest_box():
    """Graded runs of one base dx that differ by their [refine] boxes are one
    series, ordered by the finest box's spacing (campaigns/table2_refined.toml);
    a uniform run of the same finest spacing, or a graded run on another base
    dx, is not in it; another setting of the boxes' packing is physics."""
    runs = [_run("f0.05", "falling_patch_2d", 0.1, _box([0.05], [5.5], [1.7])),
            _run("f0.0125", "falling_patch_2d", 0.1,
                 _box([0.0125, 0.025, 0.05], [5.5, 6.0, 6.5], [1.7, 2.0, 2.3])),
            _run("f0.025", "falling_patch_2d", 0.1, _box([0.025, 0.05], [5.5, 6.0], [1.7, 2.0])),
            _run("u0.05", "falling_patch_2d", 0.05, {}),
            _run("u0.1", "falling_patch_2d", 0.1, {}),
            _run("b0.25_f0.0625", "falling_patch_2d", 0.25, _box([0.0625], [5.5], [1.75])),
            _run("np_f0.025", "falling_patch_2d", 0.1,
                 {**_box([0.025, 0.05], [5.5, 6.0], [1.7, 2.0]), "refine.packing": False})]
    groups = sorted([r.name for r in g] for g in _convergence_groups(runs))
    assert groups == [["f0.05", "f0.025", "f0.0125"], ["u0.1", "u0.05"]]
