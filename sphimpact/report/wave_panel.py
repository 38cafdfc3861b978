"""Report section of the hydro-elastic question (docs/METHOD.md §3.11, §8.9):
the breaking-wave impact on a rigid wall against the same impact on a wall
with an elastic panel (physics/wall_panel.py), everything at full scale
(model-scale runs Froude-scaled back as in report/wave_impact.py; the panel's
deflection x lambda). Per resolution, scale and wall treatment (first-order
or MUSCL wall pairs, numerics.wall_muscl): pocket pressure and panel
deflection against time; a table of the first pocket peak, the pocket
impulse, the wall impulse and the panel's largest deflection, each elastic
run against the rigid run of the same dx, scale and wall treatment; and
those differences against the resolution (panel_convergence), the issue's
question whether they converge."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from sphimpact.physics.effects import first_order_wall_phases
from sphimpact.report.builder import Sweep
from sphimpact.report.common import _esc, _Figures, _html_table
from sphimpact.report.wave_impact import _fs, _series


def _panel(run) -> dict:
    """E, thickness of the run's panel (empty: a rigid wall)."""
    pn = run.scene.data.get("panel") or {}
    return {"E": pn.get("youngs_modulus", math.nan), "t": pn.get("thickness", math.nan)}


def _walls(run) -> str:
    """The run's wall treatment, from the effects it recorded: MUSCL (the
    wall_muscl effect), followed by the phases that keep first-order wall pairs
    (phases.<name>.wall_muscl = false), or first-order wall pairs (METHOD §3.2)."""
    if "wall_muscl" not in str(run.row.get("effects", "")).split(","):
        return "first order"
    first = first_order_wall_phases(run.scene.data, run.scene.phases)
    return "MUSCL" + (f" ({', '.join(first)} first order)" if first else "")


def _deflection(sweep: Sweep, run):
    """(full-scale time, full-scale mid-span deflection) of an elastic run, or None."""
    from sphimpact.io.store import read_run
    ds = read_run(sweep.path / str(run.row["file"]), load=False)
    try:
        if "panel_deflection" not in ds:
            return None
        lam = run.ratio
        return (np.asarray(ds["time"].values, dtype=float) * math.sqrt(lam),
                np.asarray(ds["panel_deflection"].values, dtype=float) * lam)
    finally:
        ds.close()


def _pair_key(run) -> tuple:
    """What an elastic run and its rigid run share: the full-scale dx, the
    scaling law, the wall treatment and every physics key but the panel's."""
    return (round(run.dx * run.ratio, 9), run.law, _walls(run),
            tuple(kv for kv in run.physics() if not kv[0].startswith("panel.")))


def section_panel(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    elastic = [r for r in runs if r.scene.data.get("panel")]
    if not elastic:
        return None
    rigid = {_pair_key(r): r for r in runs if not r.scene.data.get("panel")}
    by_key: dict = {}                    # (each run's key once: it walks the scene)
    for r in elastic:
        by_key.setdefault(_pair_key(r), []).append(r)
    groups = sorted(by_key)
    fig = figs.figure(9.0, 3.2 * len(groups))
    axes = np.atleast_2d(fig.subplots(len(groups), 2, squeeze=False))
    rows = []
    for g, (ax_p, ax_w) in zip(groups, axes):
        dxfs, law, walls, _ = g
        members = ([rigid[g]] if g in rigid else []) + sorted(
            by_key[g], key=lambda r: -_panel(r)["E"])
        base = None
        for k, r in enumerate(members):
            d = _series(sweep, r)
            fs = _fs(r, d)
            pn = _panel(r)
            label = r.name if not r.scene.data.get("panel") else (
                f"{r.name} (E {pn['E'] * r.ratio:.3g} Pa at full scale)")
            ax_p.plot(d["t"], d["pocket"] / 1e3, color=f"C{k}", lw=1.3, label=label)
            wd = _deflection(sweep, r)
            if wd is not None:
                ax_w.plot(wd[0], 1e3 * wd[1], color=f"C{k}", lw=1.3, label=label)
            s = d["summary"]
            row = {"case": r.name, "law": r.law, "dx_fs_m": dxfs, "walls": walls,
                   "E_fs_Pa": pn["E"] * r.ratio if np.isfinite(pn["E"]) else math.nan,
                   "pocket_peak_fs_Pa": fs["pocket_peak_fs_Pa"],
                   "impulse_fs_Ns_m": fs["impulse_fs_Ns_m"],
                   "pocket_impulse_fs_Pa_s": fs["pocket_impulse_fs_Pa_s"],
                   # the trapped gas at its most compressed (x lambda^2: an area)
                   "pocket_area_min_fs_m2": s.get("pocket_area_min", math.nan) * r.ratio ** 2,
                   "panel_w_max_fs_m": s.get("panel_w_max", math.nan) * r.ratio,
                   "panel_w_max_fs_s": s.get("panel_w_max_time", math.nan) * math.sqrt(r.ratio),
                   # (pressure x length x time)
                   "panel_impulse_fs_Ns_m": s.get("panel_impulse", math.nan) * r.ratio ** 2.5,
                   "wall_s": float(r.row.get("wall_time_s", np.nan))}
            if base is None and not r.scene.data.get("panel"):
                base = row
            elif base is not None:
                row["peak_vs_rigid"] = row["pocket_peak_fs_Pa"] / base["pocket_peak_fs_Pa"] - 1
                row["impulse_vs_rigid"] = row["impulse_fs_Ns_m"] / base["impulse_fs_Ns_m"] - 1
                row["pocket_impulse_vs_rigid"] = (row["pocket_impulse_fs_Pa_s"]
                                                  / base["pocket_impulse_fs_Pa_s"] - 1)
                row["area_vs_rigid"] = (row["pocket_area_min_fs_m2"]
                                        / base["pocket_area_min_fs_m2"] - 1)
            rows.append(row)
        ax_p.set_title(f"dx = {dxfs:g} m at full scale, {law}, {walls} wall pairs", fontsize=9)
        ax_p.set_ylabel("pocket p - p0 [kPa]")
        ax_w.set_ylabel("panel mid-span deflection [mm]")
        for ax in (ax_p, ax_w):
            ax.set_xlabel("full-scale time [s]")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7)
    out = ["<p>The impact of campaigns/wave_panel.toml on a rigid wall and on a wall whose "
           "section y = 1.5&ndash;4.5 m (where the pocket and the crest meet it) is an elastic "
           "panel clamped at both ends (docs/METHOD.md &sect;3.11: clamped-clamped modes, "
           "geometrically linear, the wall ghosts carry its velocity and load its modes). "
           "Left: the pocket's mean gauge pressure; right: the panel's mid-span deflection "
           "(negative: pushed out of the fluid), at full scale.</p>",
           figs.save_fig(fig, "wave_panel", "rigid and elastic wall",
                         "Wave impact on a rigid wall and on an elastic wall panel: pocket "
                         "pressure and panel deflection.")]
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "wave_panel_summary")
    out.append(f'<p>Summary (<a href="{_esc(rel)}">wave_panel_summary.csv</a>), at full scale: '
               f'the first pocket peak (gauge), the pocket\'s pressure impulse (p &minus; p0 '
               f'over its first compression, from its closure until it falls back below p0), '
               f'the wall impulse (the gauges\' gauge pressure over the wall height and the '
               f'run), the pocket\'s smallest area in that compression (the trapped gas), '
               f'the panel\'s deflection of largest '
               f'magnitude and its time, the impulse of the net load on the panel (fluid '
               f'minus back pressure), and each elastic run against the rigid run of the '
               f'same resolution, scale and wall treatment (first-order or MUSCL wall pairs, '
               f'numerics.wall_muscl).</p>')
    out.append(_html_table(table, {"case": "case", "law": "law", "dx_fs_m": "dx [m]",
                                   "walls": "wall pairs",
                                   "E_fs_Pa": "E [Pa]", "pocket_peak_fs_Pa": "pocket peak [Pa]",
                                   "peak_vs_rigid": "vs rigid",
                                   "pocket_impulse_fs_Pa_s": "pocket impulse [Pa s]",
                                   "pocket_impulse_vs_rigid": "vs rigid",
                                   "impulse_fs_Ns_m": "impulse [N s/m]",
                                   "impulse_vs_rigid": "vs rigid",
                                   "pocket_area_min_fs_m2": "pocket area min [m2]",
                                   "area_vs_rigid": "vs rigid",
                                   "panel_w_max_fs_m": "panel w max [m]",
                                   "panel_w_max_fs_s": "at [s]",
                                   "panel_impulse_fs_Ns_m": "panel load impulse [N s/m]",
                                   "wall_s": "wall [s]"}))
    conv = panel_convergence(table)
    if not conv.empty and conv.groupby(["walls", "E_fs_Pa"]).size().max() > 1:
        out.append(_convergence_figure(conv, figs))
        rel = figs.save_csv(conv, "wave_panel_convergence")
        out.append(f'<p>Convergence (<a href="{_esc(rel)}">wave_panel_convergence.csv</a>): '
                   f'each panel\'s difference from the rigid wall at each resolution (full '
                   f'scale, scale 1), and its change from the next coarser resolution, in '
                   f'percentage points ("step"): the difference is converged where the last '
                   f'step is small against the difference itself.</p>')
        out.append(_html_table(conv, {"walls": "wall pairs", "E_fs_Pa": "E [Pa]",
                                      "dx_fs_m": "dx [m]",
                                      **{c: c.replace("_vs_rigid", " vs rigid")
                                         .replace("_step_pp", " step [pp]")
                                         for c in conv.columns if c.endswith(("_vs_rigid",
                                                                              "_step_pp"))}}))
    return "\n".join(out)


#: the differences from the rigid wall that panel_convergence follows
VS_RIGID = ("peak_vs_rigid", "pocket_impulse_vs_rigid", "impulse_vs_rigid", "area_vs_rigid")


def panel_convergence(table: pd.DataFrame) -> pd.DataFrame:
    """The elastic runs at scale 1 (law "none") with a rigid run to compare
    with, per wall treatment and panel stiffness, from the coarsest to the
    finest resolution: each difference from the rigid wall (VS_RIGID) and its
    step from the next coarser resolution, in percentage points (NaN at the
    coarsest)."""
    cols = [c for c in VS_RIGID if c in table.columns]
    if table.empty or "peak_vs_rigid" not in table.columns:
        return pd.DataFrame()
    el = table[(table["law"] == "none") & np.isfinite(table["E_fs_Pa"])
               & np.isfinite(table["peak_vs_rigid"])]
    parts = []
    for _, g in el.groupby(["walls", "E_fs_Pa"], sort=True):
        g = g.sort_values("dx_fs_m", ascending=False)[["walls", "E_fs_Pa", "dx_fs_m", *cols]]
        g = g.reset_index(drop=True)
        for c in cols:
            g[c.replace("_vs_rigid", "_step_pp")] = 100.0 * g[c].diff()
        parts.append(g)
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def _convergence_figure(conv: pd.DataFrame, figs: _Figures) -> str:
    labels = {"peak_vs_rigid": "pocket peak", "pocket_impulse_vs_rigid": "pocket impulse",
              "impulse_vs_rigid": "wall impulse", "area_vs_rigid": "pocket area (smallest)"}
    cols = [c for c in VS_RIGID if c in conv.columns]
    fig = figs.figure(3.0 * len(cols), 3.0)
    axes = fig.subplots(1, len(cols), squeeze=False)[0]
    for k, ((walls, E), g) in enumerate(conv.groupby(["walls", "E_fs_Pa"], sort=True)):
        for c, ax in zip(cols, axes):
            ax.plot(g["dx_fs_m"], 100.0 * g[c], "o-", color=f"C{k}", lw=1.2,
                    label=f"E {E:.3g} Pa, {walls} wall pairs")
    for c, ax in zip(cols, axes):
        ax.set_xscale("log")
        ax.invert_xaxis()                 # finer to the right
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("dx at full scale [m]")
        ax.set_ylabel(f"{labels[c]}: elastic vs rigid [%]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=6)
    return figs.save_fig(fig, "wave_panel_convergence", "elastic vs rigid against resolution",
                         "The elastic panels' differences from the rigid wall against the "
                         "resolution (scale 1): converged where the curves flatten.")
