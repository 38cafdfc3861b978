"""Report section of the dam break against an elastic obstacle (docs/METHOD.md
§8.8): the horizontal displacement of the obstacle's top-left corner of every
run against the published curves (Meduri et al. 2017, Ryzhakov et al. 2010);
the structure's energy against the fluid's work on it and the fluid's force;
a table of the summary (cases/elastic_obstacle_2d.ElasticObstacle2D.summary);
the particles of the finest run."""
from __future__ import annotations

import numpy as np
import pandas as pd

from sphimpact.report.builder import Sweep
from sphimpact.report.common import _esc, _Figures, _html_table

_LABELS = {"meduri_2017": "Meduri et al. 2017 (PFEM-FEM)",
           "ryzhakov_2010": "Ryzhakov et al. 2010 (monolithic PFEM)"}


def _series(sweep: Sweep, run) -> dict:
    """The run's structure columns and summary (cached)."""
    if "elastic_obstacle" in run.cache:
        return run.cache["elastic_obstacle"]
    from sphimpact.io.store import read_run
    ds = read_run(sweep.path / str(run.row["file"]))
    try:
        sc = run.scene
        d = {k: np.asarray(ds[k].values, dtype=float) for k in
             ("time", "structure_dx", "structure_force_x", "structure_work",
              "structure_kinetic", "structure_strain")}
        d["summary"] = sc.case.summary(ds, sc)
    finally:
        ds.close()
    run.cache["elastic_obstacle"] = d
    return d


def section_elastic_obstacle(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    from sphimpact.validation import published, source_note
    if not runs:
        return None
    fig = figs.figure(8.0, 8.0)
    ax_d, ax_e, ax_f = fig.subplots(3, 1)
    for name, ls in zip(_LABELS, ("--", ":")):
        dd = published("elastic_obstacle_2d", name)
        ax_d.plot(dd["t"], 1e3 * dd["dx"], ls, color="k", lw=1.3, label=_LABELS[name])
    rows = []
    for k, r in enumerate(runs):
        d = _series(sweep, r)
        sc = r.scene
        colour = f"C{k % 10}"
        label = f"{r.name} (dx {sc.get('numerics.dx'):.4g} m)"
        ax_d.plot(d["time"], 1e3 * d["structure_dx"], color=colour, lw=1.4, label=label)
        ax_e.plot(d["time"], d["structure_work"], color=colour, lw=1.4,
                  label=f"{r.name}: work of the fluid")
        ax_e.plot(d["time"], d["structure_kinetic"] + d["structure_strain"], "--",
                  color=colour, lw=1.0, label=f"{r.name}: kinetic + strain energy")
        ax_f.plot(d["time"], d["structure_force_x"], color=colour, lw=1.0, label=label)
        rows.append({"case": r.name, "dx_m": sc.get("numerics.dx"), **d["summary"],
                     "steps": float(r.row.get("n_steps", np.nan)),
                     "wall_s": float(r.row.get("wall_time_s", np.nan))})
    ax_d.set_ylabel("top-left corner dx [mm]")
    ax_e.set_ylabel("energy [J/m]")
    ax_f.set_ylabel("fluid force F_x [N/m]")
    ax_f.set_xlabel("t [s]")
    for ax in (ax_d, ax_e, ax_f):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    out = ["<p>A water column 0.146 m &times; 0.292 m collapses against an elastic obstacle "
           "(0.080 m &times; 0.012 m, E = 1 MPa, &rho;<sub>s</sub> = 2500 kg/m&sup3;) clamped on "
           "the floor of a 0.584 m tank (Walhorn et al. 2005; docs/METHOD.md &sect;3.10, "
           "&sect;8.8). The obstacle is a co-rotational beam whose section is filled with "
           "boundary particles; the fluid's pair forces load it, its motion moves them. Top: "
           "the horizontal displacement of its top-left corner against two published "
           "computations (their difference is the spread of the references). Middle: the "
           "structure's kinetic + strain energy against the work the fluid did on it (equal "
           "up to RK4's own dissipation). Bottom: the fluid's horizontal force on it.</p>",
           figs.save_fig(fig, "elastic_obstacle", "elastic obstacle tip displacement",
                         "Dam break against an elastic obstacle: tip displacement, energy "
                         "and force.")]
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "elastic_obstacle_summary")
    out.append(f'<p>Summary (<a href="{_esc(rel)}">elastic_obstacle_summary.csv</a>): the '
               f'corner\'s peak displacement and its time, its value at 0.4 s, the peaks of '
               f'the published curves, the RMS difference to each over the run relative to '
               f'its peak, the largest |work &minus; energy| relative to the largest work, '
               f'steps and wall time.</p>')
    out.append(_html_table(table, {"case": "case", "dx_m": "dx [m]", "tip_peak": "peak [m]",
                                   "tip_peak_time": "at [s]", "tip_at_0.4": "at 0.4 s [m]",
                                   "meduri_2017_peak": "Meduri peak",
                                   "meduri_2017_peak_time": "at",
                                   "ryzhakov_2010_peak": "Ryzhakov peak",
                                   "ryzhakov_2010_peak_time": "at",
                                   "meduri_2017_rms": "RMS vs Meduri",
                                   "ryzhakov_2010_rms": "RMS vs Ryzhakov",
                                   "structure_energy_balance": "energy balance",
                                   "steps": "steps", "wall_s": "wall [s]"}))
    out.extend(_fields(sweep, runs, figs))
    out.append("<p>Sources: " + "; ".join(_esc(source_note("elastic_obstacle_2d", n))
                                          for n in _LABELS) + "</p>")
    return "\n".join(out)


#: Instants of the field pictures (s): the surge reaches the obstacle, the
#: largest deflection, the overflow, the late flow.
FIELD_TIMES = (0.15, 0.22, 0.3, 0.45)


def _fields(sweep: Sweep, runs: list, figs: _Figures) -> list[str]:
    """Gauge pressure and speed of the particles of the finest run (the
    obstacle is the gap the fluid leaves around it)."""
    from sphimpact.report.fields import field_figure, load_snapshot, nearest, snapshot_times
    r = min(runs, key=lambda r: r.dx)
    sc = r.scene
    path = sweep.path / str(r.row["file"])
    st = snapshot_times(path)
    ks = nearest(st, list(FIELD_TIMES))
    snaps = [load_snapshot(path, k) for k in ks]
    box = (0.0, sc.get("geometry.tank_length"), 0.0, 0.35)
    times = ", ".join(f"{st[k]:.2f}" for k in ks)
    return [f"<p>The particles of {_esc(r.name)} (dx = {r.dx:g} m) at t = {times} s: gauge "
            f"pressure (top) and speed (bottom); the obstacle is the gap in the water.</p>",
            field_figure(figs, "elastic_obstacle_fields", snaps, 0.0, box, r.dx,
                         f"{r.name}: gauge pressure and speed",
                         "Dam break against an elastic obstacle: particles coloured by gauge "
                         "pressure and by speed.", "elastic-obstacle particle fields")]
