"""Report section: conservation and energy of each run (any kind).

What "numerically stable" means for a hard case, beyond no void and no
failure (report/gas_pocket.section_void): mass to round-off, per phase and in
all, and a fluid (+ structure) energy that does not rise (docs/METHOD.md
§2.2: the Riemann fluxes dissipate; every rise is a defect of the scheme or of
a coupling, METHOD §3.11). The energy checked is the fluid's kinetic +
potential + barotropic internal energy plus the work the fluid has done on
any structure (the spring wall, the beam, the wall panel: their *_work
columns), so that energy handed to a structure is not counted as lost and
energy it hands back not as a rise. A run with a prescribed wall motion is
driven (that wall does work nobody books): its energy is not checked.

A phase the case creates as a marker of another (Case.marker_phases: the wave
impact's entrapped pocket is its gas) is counted with that phase: mass moves
between them by relabelling, not by a flux.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from sphimpact.report.builder import Sweep
from sphimpact.report.common import _esc, _Figures, _html_table
from sphimpact.workflow.analysis import phase_mass_errors

#: A step's rise of the energy counted as one when above this fraction of the
#: initial energy: the round-off of a sum of ~10^4-10^5 particle energies is
#: ~10^-12 of it (float64, eps 1.1e-16, times the particle count).
RISE_TOL = 1e-11
#: The columns of the fluid's work on a structure (physics/effects.py).
WORK_COLUMNS = ("spring_work", "structure_work", "panel_work")


def run_health(ds, markers: dict) -> dict:
    """The conservation figures of one stored run (an open dataset)."""
    names = [str(n) for n in ds["phase_name"].values]
    m = np.asarray(ds["phase_mass"].values, dtype=float)
    rel = phase_mass_errors(m, names, markers)
    total = m.sum(axis=0)
    out = {"mass_error": float(np.max(np.abs(total / total[0] - 1.0))),
           "phase_mass_error": max(rel.values()) if rel else np.nan}
    effects = str(ds.attrs.get("effects", "")).split(",")
    nan = {"energy_rises": np.nan, "energy_rise_max": np.nan, "energy_rises_sum": np.nan,
           "energy_change": np.nan}
    if "wall_motion" in effects or "total_energy" not in ds:
        return {**out, **nan}
    e = np.asarray(ds["total_energy"].values, dtype=float).copy()
    for c in WORK_COLUMNS:
        if c in ds:
            e += np.nan_to_num(np.asarray(ds[c].values, dtype=float))
    ref = abs(e[0]) if e[0] != 0.0 else float(np.max(np.abs(e)))
    de = np.diff(e) / ref
    up = de[de > RISE_TOL]
    return {**out, "energy_rises": int(up.size),
            "energy_rise_max": float(up.max()) if up.size else 0.0,
            "energy_rises_sum": float(up.sum()), "energy_change": float((e[-1] - e[0]) / ref)}


def section_health(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    from sphimpact.io.store import read_run
    rows = []
    for r in runs:
        ds = read_run(sweep.path / str(r.row["file"]), load=False)
        try:
            rows.append({"case": r.name, "steps": int(ds.attrs.get("n_steps", 0)),
                         **run_health(ds, r.scene.case.marker_phases)})
        finally:
            ds.close()
    if not rows:
        return None
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "health")
    return "\n".join([
        "<p>Conservation (docs/METHOD.md &sect;2.2): the largest relative error of the "
        "mass over all phases and of one phase (a case's marker phase counted with its "
        "parent, the entrapped pocket with its gas); the energy of the fluid plus the work "
        "it did on any structure, relative to its initial value: the steps where it rose by "
        f"more than {RISE_TOL:g} (round-off), the largest rise, their sum, and the change "
        "from start to end (negative: dissipated). A driven wall's run is not checked.</p>",
        f'<p><a href="{_esc(rel)}">health.csv</a>:</p>',
        _html_table(table, {"case": "case", "steps": "steps", "mass_error": "mass error",
                            "phase_mass_error": "phase mass error",
                            "energy_rises": "energy rises (steps)",
                            "energy_rise_max": "largest rise / E0",
                            "energy_rises_sum": "sum of rises / E0",
                            "energy_change": "change / E0"})])


__all__ = ["run_health", "section_health", "RISE_TOL"]
