"""Report section of the 2D dam break (docs/METHOD.md §8.7): the surge front of
the column 2a high and a wide against Martin & Moyce (1952, two column sizes)
and Koshizuka & Oka (1996); the far-wall pressure of the column H high and 2H
wide against Buchner (2002); the front of every run in x/H against t sqrt(g/H);
a table of the summary (cases/dam_break_2d.DamBreak2D.summary)."""
from __future__ import annotations

import numpy as np
import pandas as pd

from sphimpact.report.builder import Sweep
from sphimpact.report.common import _esc, _Figures, _html_table

_LABELS = {"martin_moyce_1952": "Martin & Moyce 1952, a = 2.25 in",
           "martin_moyce_1952_small": "Martin & Moyce 1952, a = 1.125 in",
           "koshizuka_oka_1996": "Koshizuka & Oka 1996"}


def _series(sweep: Sweep, run) -> dict:
    """The run's front (snapshots), far-wall pressure and summary (cached)."""
    if "dam_break" in run.cache:
        return run.cache["dam_break"]
    from sphimpact.io.store import read_run
    ds = read_run(sweep.path / str(run.row["file"]))
    try:
        sc = run.scene
        case = sc.case
        tsnap = np.asarray(ds["snapshot_time"].values, dtype=float)
        front = case.surge_front(ds["x"].values, ds["y"].values, sc.get("numerics.dx"))
        d = {"time": np.asarray(ds["time"].values, dtype=float),
             "p_wall": np.asarray(ds["probe_pressure"].values[0], dtype=float),
             "tsnap": tsnap, "front": front, "summary": case.summary(ds, sc)}
    finally:
        ds.close()
    run.cache["dam_break"] = d
    return d


def section_dam_break(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    from sphimpact.validation import published, source_note
    if not runs:
        return None
    fig = figs.figure(8.0, 12.0)
    ax_mm, ax_p, ax_s, ax_x = fig.subplots(4, 1)
    for name, mk in zip(_LABELS, ("o", "s", "^")):
        dd = published("dam_break_2d", name)
        ax_mm.plot(dd["T"], dd["Z"], mk, ms=4, mfc="none", color="k", label=_LABELS[name])
    mps = published("dam_break_2d", "koshizuka_oka_1996_mps")
    ax_mm.plot(mps["T"], mps["Z"], "--", color="0.5", lw=1.0,
               label="Koshizuka & Oka 1996, MPS computation")
    bu = published("dam_break_2d", "buchner_2002")
    ax_p.plot(bu["T"], bu["P"], "o", ms=3, mfc="none", color="k", label="Buchner 2002")
    # TrixiParticles' computation of the column H high and 2H wide (another SPH code)
    tf = published("dam_break_2d", "trixiparticles_front")
    tw = published("dam_break_2d", "trixiparticles_wall")
    ax_x.plot(tf["T"], tf["Z_wcsph_400"], "k--", lw=1.0,
              label="TrixiParticles WCSPH, H/dx = 400 (column 2H wide)")
    sensors = {}
    rows = []
    for k, r in enumerate(runs):
        d = _series(sweep, r)
        sc = r.scene
        g = sc.get("scene.gravity")
        H = sc.get("geometry.column_height")
        a = sc.get("geometry.column_width")
        rho = sc.data["phases"]["liquid"]["rho0"]
        colour = f"C{k % 10}"
        label = f"{r.name} (dx {sc.get('numerics.dx'):.4g} m)"
        ts = np.sqrt(g / H)
        ax_x.plot(d["tsnap"] * ts, d["front"] / H, color=colour, lw=1.4, label=label)
        if sc.case.is_martin_moyce(sc):
            ax_mm.plot(d["tsnap"] * np.sqrt(2 * g / a), d["front"] / a, color=colour, lw=1.4,
                       label=label)
        elif (sensor := sc.case.sph_ref_sensor(sc)) is not None:
            sensors[sensor] = sc.get("geometry.probe_height") / H
            ax_s.plot(d["time"] * ts, d["p_wall"] / (rho * g * H), color=colour, lw=1.0,
                      label=f"{label}, at {sensor}")
        else:
            ax_p.plot(d["time"] * ts, d["p_wall"] / (rho * g * H), color=colour, lw=1.0,
                      label=label)
        rows.append({"case": r.name, "dx_m": sc.get("numerics.dx"), **d["summary"],
                     "wall_s": float(r.row.get("wall_time_s", np.nan))})
    ax_mm.set_xlabel("T = t sqrt(2g/a)")
    ax_mm.set_ylabel("Z = x_front / a")
    ax_mm.set_title("column a wide, 2a high", fontsize=9)
    ax_p.set_xlabel("t sqrt(g/H)")
    ax_p.set_ylabel("p / (rho g H), far wall at 0.2 H")
    ax_p.set_title("column 2H wide, H high, tank 5.366 H (acoustic spikes clipped)", fontsize=9)
    ax_p.set_ylim(-0.5, 1.5)
    for sensor, ys in sorted(sensors.items()):
        ax_s.plot(tw["T"], tw[f"{sensor}_wcsph_400"], "k--" if sensor == "P3" else "k:", lw=1.0,
                  label=f"TrixiParticles WCSPH H/dx = 400, {sensor} ({ys:.3g} H)")
    ax_s.set_xlabel("t sqrt(g/H)")
    ax_s.set_ylabel("p / (rho g H), far wall")
    ax_s.set_title("the same column at TrixiParticles' sensors (De Courcy et al. 2024)",
                   fontsize=9)
    ax_s.set_xlim(0.0, 7.0)
    ax_s.set_ylim(-0.5, 1.5)
    ax_x.set_xlabel("t sqrt(g/H)")
    ax_x.set_ylabel("x_front / H")
    for ax in (ax_mm, ax_p, ax_s, ax_x):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    out = ["<p>Liquid only: a free surface at the ambient pressure, gauge pressures "
           "(docs/METHOD.md &sect;3.8, &sect;8.7). Top: the surge front (the largest x of the "
           "particles within 4 spacings of the floor) of the column a wide and 2a high, "
           "against the experiments (their spread: two column sizes and two "
           "laboratories). Second: the far-wall pressure of the column H high and 2H wide, "
           "0.2 H above the floor, against Buchner's measurement. Third: the same column's "
           "far-wall pressure at 0.1 H and 0.267 H against the computation of another SPH "
           "code (TrixiParticles.jl, weakly compressible SPH at H/dx = 400: a converged "
           "computation, not an experiment). Bottom: every run's front, with "
           "TrixiParticles' for the column 2H wide.</p>",
           figs.save_fig(fig, "dam_break", "dam-break front and wall pressure",
                         "Dam break: surge front and far-wall pressure against the "
                         "published experiments.")]
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "dam_break_summary")
    out.append(f'<p>Summary (<a href="{_esc(rel)}">dam_break_summary.csv</a>): front at '
               f't&radic;(g/H) = 1 and 2 (x/H), its arrival at the far wall, the far wall\'s '
               f'rise past 0.3 &rho;gH and its mean over 3 &le; t&radic;(g/H) &le; 5.5 against '
               f'Buchner\'s, the first peak (p/&rho;gH: an acoustic spike) and its time; for '
               f'the column 2a high the largest '
               f'and the mean relative difference of Z to Martin &amp; Moyce\'s a = 2.25 in '
               f'set and how many of its points lie inside the band of the three '
               f'experiments; for the column 2H wide the largest and the mean relative '
               f'difference of its front to TrixiParticles\' WCSPH at H/dx = 400 over '
               f'0.5 &le; t&radic;(g/H) &le; 2.2 (before the far wall; its own runs at '
               f'H/dx = 80 and EDAC differ from it by up to the spread shown), and where the '
               f'probe sits at one of its sensors the plateau mean there against its '
               f'runs\'.</p>')
    out.append(_html_table(table, {"case": "case", "dx_m": "dx [m]",
                                   "front_at_1": "x/H at 1", "front_at_2": "x/H at 2",
                                   "front_arrival": "arrival", "wall_rise": "rise",
                                   "buchner_wall_rise": "Buchner", "wall_plateau": "plateau",
                                   "buchner_wall_plateau": "Buchner",
                                   "wall_peak": "wall peak", "wall_peak_time": "at", "front_error_max": "front max err",
                                   "front_error_mean": "front mean err",
                                   "front_in_band": "in band", "front_points": "of",
                                   "front_vs_sph_ref_max": "front vs Trixi max",
                                   "front_vs_sph_ref_mean": "mean",
                                   "sph_ref_front_spread": "Trixi spread",
                                   "sph_ref_sensor": "sensor",
                                   "wall_plateau_at_sensor": "plateau there",
                                   "sph_ref_plateau_wcsph_400": "Trixi 400",
                                   "sph_ref_plateau_wcsph_80": "Trixi 80",
                                   "sph_ref_plateau_edac_400": "Trixi EDAC",
                                   "wall_s": "wall [s]"}))
    out.extend(_fields(sweep, runs, figs))
    out.append("<p>Sources: " + "; ".join(
        _esc(source_note("dam_break_2d", n))
        for n in list(_LABELS) + ["koshizuka_oka_1996_mps", "buchner_2002",
                                  "trixiparticles_front"]) + "</p>")
    return "\n".join(out)


#: Instants of the field pictures, t sqrt(g/H): the collapse, the impact on the far
#: wall, the run-up, its plunge.
FIELD_TIMES = (1.0, 2.6, 4.0, 6.0)


def _fields(sweep: Sweep, runs: list, figs: _Figures) -> list[str]:
    """Gauge pressure and speed of the particles of the finest run of the
    default column (report/fields.py), at FIELD_TIMES."""
    from sphimpact.report.fields import field_figure, load_snapshot, nearest, snapshot_times
    cands = [r for r in runs if not r.scene.case.is_martin_moyce(r.scene)]
    if not cands:
        return []
    r = min(cands, key=lambda r: r.dx)
    sc = r.scene
    H, g = sc.get("geometry.column_height"), sc.get("scene.gravity")
    path = sweep.path / str(r.row["file"])
    st = snapshot_times(path)
    ks = nearest(st, [T / np.sqrt(g / H) for T in FIELD_TIMES])
    snaps = [load_snapshot(path, k) for k in ks]
    box = (0.0, sc.get("geometry.tank_length"), 0.0, sc.get("geometry.tank_height"))
    times = ", ".join(f"{st[k] * np.sqrt(g / H):.2f}" for k in ks)
    return [f"<p>The particles of {_esc(r.name)} (dx = {r.dx:g} m) at t&radic;(g/H) = "
            f"{times}: gauge pressure (top) and speed (bottom).</p>",
            field_figure(figs, "dam_break_fields", snaps, 0.0, box, r.dx,
                         f"{r.name}: gauge pressure and speed",
                         "Dam break: particles coloured by gauge pressure and by speed.",
                         "dam-break particle fields")]

