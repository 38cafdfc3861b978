"""Report sections of the 2D falling liquid patch (docs/METHOD.md §8.2, paper
Table 2 and Figs 7-10), everything at full scale: model-scale (1:lambda)
runs are Froude-scaled back (docs/METHOD.md §4): times and velocities x
sqrt(lambda), lengths x lambda, gauge pressures x lambda rho_l,fs/rho_l,ms.

* bottom pressure (paper Figs 8-9): per variant group the bottom-centre
  gauge pressure with the free-fall touch-down (``FallingPatch2D.free_fall``);
  per run the peak, its time, rise time, pulse width and the dominant
  frequency after the first pulse (PFS1's gas-pocket oscillation);
* interface velocity on the centre line (paper Fig. 7) against free fall
  -g t, v at 0.4 s, and R2 - R1 at R1's rise time with the peak and
  pulse-width ratios;
* particles (paper Fig. 10) of the scale-1 runs at the snapshot nearest
  the peak and the last one, half tanks mirrored;
* pressure and velocity fields (paper Figs 8 and 13) of the scale-1 runs
  at four instants around the impact, and an animation of the impact
  window (report/fields.py);
* minimum filling ratio (void cavities), phase-mass error, gas in and
  under the liquid at the end;
* convergence of the peak and its time with dx, when runs differ only
  by dx;
* the cost of accuracy (issue 13): the peak, the pulse's impulse and the
  rise time against the group's finest run, against wall time, with the
  Pareto front (report/cost.section_cost_finest).

The run metrics shown (v at 0.4 s, gas in and under the liquid, ...) are
the index.csv columns of ``FallingPatch2D.summary`` (cases/falling_patch_2d.py).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from sphimpact.report.builder import RunData, Sweep
from sphimpact.report.cost import section_cost_finest
from sphimpact.report.common import (LAW_LABEL, LAW_ORDER, _axis_name, _case_title, _cmap,
                                     _convergence_groups, _esc, _Figures, _first_pos, _fmt,
                                     _full_scale, _html_table, _pct, _slug, _variant_key,
                                     _variant_title, resolution)

#: Filling ratio below which a void cavity is flagged (Section "Filling ratio").
FILLING_THRESHOLD = 0.8
#: Full-scale time of the paper's interface-velocity check (Fig. 7), s.
PATCH_T_CHECK = 0.4
#: Relative change of the peak between the two finest dx above which the
#: convergence section says "not converged".
PATCH_CONVERGED = 0.05
_GAS_COLOUR, _LIQUID_COLOUR = "#9ecae1", "#08519c"
#: Metrics of the cost section: (index column, label, how the difference is taken).
#: The rise time is compared in units of the finest run's pulse width (its
#: absolute value, ~0.53 s, is mostly the fall).
PATCH_COST_METRICS = (("peak_gauge_Pa", "peak difference", "rel"),
                      ("impulse", "impulse difference", "rel"),
                      ("rise_time", "rise-time difference / pulse width", ("width", "pulse_width")))
#: Full-scale instants of the field pictures, s: gas squeezed out under the
#: falling patch, free-fall touch-down (0.553 s), the bottom-pressure peak
#: (~0.57 s at dx = 0.1 m) and the gas jets after it. [choice: the instants
#: of the paper's figures are not known to us; these bracket the impact]
FIELD_TIMES = (0.50, 0.55, 0.57, 0.65)
#: Full-scale time window of the animation, s, and its largest frame count.
ANIMATION_WINDOW = (0.45, 0.75)
ANIMATION_FRAMES = 40


def _ordered_patch_runs(sweep: Sweep, runs: list) -> list:
    """Runs by variant group (first appearance), then scale 1 / PFS / CFS, then index order."""
    first = {}
    for r in sorted(runs, key=lambda r: int(r.row.get("_pos", 0))):
        first.setdefault(_variant_key(sweep, r), len(first))
    return sorted(runs, key=lambda r: (first[_variant_key(sweep, r)], LAW_ORDER.get(r.law, 9),
                                       int(r.row.get("_pos", 0))))


def _scale_one(sweep: Sweep, runs: list) -> list:
    """The scale-1 runs, in report order."""
    return [r for r in _ordered_patch_runs(sweep, runs) if r.law == "none"]


def _rho_l_fs(sweep: Sweep, runs: list, run: RunData) -> float:
    """Full-scale liquid density: that of the variant's scale-1 run (else the run's own)."""
    key = _variant_key(sweep, run)
    base = next((r for r in runs if r.law == "none" and _variant_key(sweep, r) == key), run)
    return float(base.scene.data["phases"]["liquid"]["rho0"])


def _pa(v) -> str:
    """A pressure in Pa, to the pascal."""
    return "" if v is None or not math.isfinite(v) else f"{v:.0f}"


def _row_float(run: RunData, key: str) -> float:
    try:
        v = float(run.row.get(key, math.nan))
    except (TypeError, ValueError):
        return math.nan
    return v


def _patch(sweep: Sweep, runs: list, run: RunData) -> dict:
    """Full-scale series and metrics of one falling-patch run (cached on the run).

    Bottom-centre gauge pressure, its peak (maximum of the trace, as in
    FallingPatch2D.summary), rise time, pulse width, the dominant frequency
    after the first pulse; the centre-line interface velocity and height; the
    filling ratio; the phase masses; free-fall touch-down."""
    if "patch" in run.cache:
        return run.cache["patch"]
    from sphimpact.io.store import read_run
    from sphimpact.workflow.analysis import dominant_frequency, pulse_width, rise_time
    lam = run.ratio
    sq = math.sqrt(lam)
    t_fs, gauge = _full_scale(run, _rho_l_fs(sweep, runs, run))
    k = int(np.argmax(gauge))
    peak, t_peak = float(gauge[k]), float(t_fs[k])
    width = pulse_width(t_fs, gauge, 0.0)
    d = {"t": t_fs, "gauge": gauge, "peak": peak, "t_peak": t_peak,
         "rise": rise_time(t_fs, gauge, 0.0), "width": width,
         # PFS1's gas-pocket oscillation (docs/METHOD.md §8.2) shows as a dominant
         # frequency of the trace after the first pulse
         "freq": dominant_frequency(t_fs, gauge, t_from=t_peak + width)}
    t_ff, v_ff = run.scene.case.free_fall(run.scene)
    d["t_ff"], d["v_ff"] = t_ff * sq, v_ff * sq
    d["g"] = float(run.scene.get("scene.gravity"))
    ds = read_run(sweep.path / str(run.row["file"]), load=False)
    try:
        names = [str(n) for n in ds["interface_name"].values] if "interface_name" in ds else []
        i = names.index("centre_line") if "centre_line" in names else 0
        d["v"] = (np.asarray(ds["interface_velocity"].values[i], dtype=float) * sq
                  if "interface_velocity" in ds else None)
        d["z"] = (np.asarray(ds["interface_height"].values[i], dtype=float) * lam
                  if "interface_height" in ds else None)
        d["filling"] = (np.asarray(ds["filling_min"].values, dtype=float)
                        if "filling_min" in ds else None)
        for v in ("void_particles", "void_fraction"):
            d[v] = np.asarray(ds[v].values, dtype=float) if v in ds else None
        d["mass"] = np.asarray(ds["phase_mass"].values, dtype=float)
        d["phase_names"] = [str(n) for n in ds["phase_name"].values]
        d["snapshot_time"] = np.asarray(ds["snapshot_time"].values, dtype=float) * sq
    finally:
        ds.close()
    run.cache["patch"] = d
    return d


def _patch_snapshot(sweep: Sweep, run: RunData, k: int) -> dict:
    """Particle positions, phase names and pressures of snapshot ``k`` (model scale)."""
    from sphimpact.io.store import read_run
    ds = read_run(sweep.path / str(run.row["file"]), load=False)
    try:
        names = [str(n) for n in ds["phase_name"].values]
        out = {v: np.asarray(ds[v].values[k]) for v in ("x", "y", "phase", "p")}
        out["gas_id"] = names.index("gas") if "gas" in names else -1
    finally:
        ds.close()
    return out


def _run_label(r: RunData) -> str:
    return (f"{r.name}: {LAW_LABEL.get(r.law, r.law)}"
            + ("" if r.law == "none" else f" 1:{r.ratio:g} \u2192 full scale"))


_PATCH_COLOURS = {"none": "C0", "pfs": "C1", "cfs": "C2"}
_PATCH_STYLES = {"none": "-", "pfs": "-", "cfs": "--"}


def _patch_style(r: RunData, group: int | None = None) -> dict:
    """Line style of a run: scale 1 thick. Within one variant group
    (``group`` None) colour by law; on axes with several groups colour by
    group and line style by law (CFS dashed over its scale-1 run)."""
    lw = 2.2 if r.law == "none" else 1.2
    if group is None:
        return {"color": _PATCH_COLOURS.get(r.law, "C3"), "ls": _PATCH_STYLES.get(r.law, "-"),
                "lw": lw}
    return {"color": f"C{group % 10}", "ls": {"none": "-", "pfs": "-.", "cfs": "--"}.get(r.law, ":"),
            "lw": lw}


def _group_indices(sweep: Sweep, runs: list) -> dict:
    """Variant key -> index of its group, in order of first appearance."""
    out = {}
    for r in sorted(runs, key=lambda r: int(r.row.get("_pos", 0))):
        out.setdefault(_variant_key(sweep, r), len(out))
    return out


def section_pressure(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Paper Figs 8-9 (docs/METHOD.md §8.2): bottom-centre gauge pressure at full
    scale per variant group (scale 1, PFS and CFS Froude-scaled back), the
    free-fall touch-down time, and per run the peak, rise time, pulse width
    and the dominant frequency after the first pulse (PFS1's gas-pocket
    oscillation, absent from R1)."""
    groups = {}
    for r in runs:
        groups.setdefault(_variant_key(sweep, r), []).append(r)
    out = ['<p>Gauge pressure p &minus; p<sub>0</sub> at the centre of the bottom wall, at full '
           'scale. Model-scale runs (1:&lambda;) are Froude-scaled back with '
           '<code>analysis.full_scale</code>: t<sub>fs</sub> = t<sub>ms</sub>&radic;&lambda;, '
           '(p &minus; p<sub>0</sub>)<sub>fs</sub> = (p &minus; p<sub>0</sub>)<sub>ms</sub> '
           '&lambda; &rho;<sub>l,fs</sub>/&rho;<sub>l,ms</sub>. Dotted vertical line: touch-down '
           'of the patch in free fall (no gas), t = &radic;(2 h<sub>drop</sub>/g). Right: zoom '
           'on the impact.</p>']
    rows = []
    for gi, key in enumerate(sorted(groups, key=lambda k: _first_pos(groups[k]))):
        grp = _ordered_patch_runs(sweep, groups[key])
        data = [_patch(sweep, runs, r) for r in grp]
        t_max = min(float(d["t"][-1]) for d in data)
        t_ff = data[0]["t_ff"]
        zoom = t_max > t_ff - 0.1
        fig = figs.figure(9.0, 4.0)
        axes = fig.subplots(1, 2, width_ratios=[1.5, 1.0]) if zoom else [fig.add_subplot()]
        for r, d in zip(grp, data):
            st = _patch_style(r)
            for a in axes:
                a.plot(d["t"], d["gauge"], st["ls"], color=st["color"], lw=st["lw"],
                       label=_run_label(r) if a is axes[0] else None)
            rows.append({"variant": _variant_title(sweep, r), "case": r.name, "law": r.law,
                         "ratio": r.ratio, "dx_m": r.dx, "peak_fs_Pa": d["peak"],
                         "t_peak_fs_s": d["t_peak"], "rise_time_fs_s": d["rise"],
                         "pulse_width_fs_s": d["width"], "dominant_freq_fs_Hz": d["freq"],
                         "t_free_fall_fs_s": d["t_ff"], "touch_down_speed_fs_m_s": d["v_ff"],
                         "t_end_fs_s": float(d["t"][-1])})
        for a in axes:
            if t_ff <= t_max:
                a.axvline(t_ff, color="k", ls=":", lw=1.0)
            a.grid(True, alpha=0.3)
            a.set_xlabel(r"full-scale time $t_{fs} = t_{ms}\sqrt{\lambda}$  [s]")
        # (outside the axes, a text would collapse the constrained layout)
        axes[0].annotate("free-fall touch-down" if t_ff <= t_max else
                         f"free-fall touch-down at {t_ff:.3f} s, after the run's end \u2192",
                         xy=(min(t_ff, t_max), 1.0), xycoords=("data", "axes fraction"),
                         xytext=(-3, -3), textcoords="offset points", ha="right", va="top",
                         fontsize=7.5, color="0.3")
        axes[0].set_xlim(0.0, t_max)
        axes[0].set_ylabel(r"full-scale gauge pressure $p - p_0$  [Pa]")
        if zoom:
            lo, hi = max(0.0, t_ff - 0.1), min(t_max, t_ff + 0.15)
            axes[1].set_xlim(lo, hi)
            axes[1].set_title("impact (zoom)", fontsize=9)
            axes[0].axvspan(lo, hi, color="0.92", zorder=0)
        title = _variant_title(sweep, grp[0])
        fig.suptitle(f"{title}: bottom-centre pressure at full scale"
                     + (f" (Froude scaling, \u03bb = {grp[-1].ratio:g})"
                        if any(r.law != "none" for r in grp) else ""), fontsize=10)
        fig.legend(fontsize=7.5, loc="outside lower center", ncol=3)
        out.append(figs.save_fig(
            fig, f"patch_pressure_{_slug('_'.join(key))}",
            f"{title} bottom-centre gauge pressure at full scale",
            f"{_esc(title)}: bottom-centre gauge pressure (Pa) against full-scale time (s); "
            "dotted: free-fall touch-down."))
    table = pd.DataFrame(rows)
    base = {rec["variant"]: rec for rec in rows if rec["law"] == "none"}
    for c, src in (("peak_over_scale1", "peak_fs_Pa"), ("width_over_scale1", "pulse_width_fs_s")):
        table[c] = [rec[src] / base[rec["variant"]][src] if rec["variant"] in base else math.nan
                    for rec in rows]
    rel = figs.save_csv(table, "patch_pressure")
    out.append("<p>Per run, at full scale: maximum gauge pressure and its time, rise time "
               "(first time above 10 % of the maximum, <code>analysis.rise_time</code>), pulse "
               "width at half maximum (<code>analysis.pulse_width</code>), and the dominant "
               "frequency of the trace after the first pulse (from t<sub>peak</sub> + pulse "
               "width to the end, <code>analysis.dominant_frequency</code>; empty when too "
               "little trace is left): the gas-pocket oscillation that partial Froude scaling "
               "adds (PFS1) and that the full-scale R1 lacks. "
               f'<a href="{_esc(rel)}">patch_pressure.csv</a>:</p>')
    out.append(_html_table(table, {"case": "case", "law": "law", "ratio": "\u03bb",
                                   **({"variant": "variant"} if sweep.axes else {}),
                                   "peak_fs_Pa": "peak p\u2212p\u2080 [Pa]",
                                   "t_peak_fs_s": "t peak [s]", "rise_time_fs_s": "rise time [s]",
                                   "pulse_width_fs_s": "pulse width [s]",
                                   "dominant_freq_fs_Hz": "dominant freq. after peak [Hz]",
                                   "peak_over_scale1": "peak / scale-1 peak",
                                   "t_free_fall_fs_s": "free-fall touch-down [s]"},
                           {"law": lambda v: LAW_LABEL.get(str(v), str(v)),
                            "peak_fs_Pa": _pa}))
    return "\n".join(out)


def _axes_key(sweep: Sweep, run: RunData) -> tuple:
    return tuple(repr(run.row.get(a)) for a in sweep.axes)


def section_velocity(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Paper Fig. 7 (docs/METHOD.md §8.2): vertical velocity of the liquid's lower
    interface on the centre line at full scale against free fall; R2 - R1 at
    R1's rise time (heavy gas decelerates the liquid ~40 cm/s earlier)."""
    all_runs = runs
    runs = [r for r in _ordered_patch_runs(sweep, all_runs)
            if _patch(sweep, all_runs, r)["v"] is not None]
    if not runs:
        return '<p class="note">No interface-velocity probe stored in these runs.</p>'
    fig = figs.figure(8.0, 4.4)
    ax = fig.add_subplot()
    gidx = _group_indices(sweep, runs)
    rows = []
    t_max = 0.0
    for r in runs:
        d = _patch(sweep, runs, r)
        st = _patch_style(r, gidx[_variant_key(sweep, r)])
        ax.plot(d["t"], d["v"], st["ls"], color=st["color"], lw=st["lw"], label=_run_label(r))
        t_max = max(t_max, float(d["t"][-1]))
        sq = math.sqrt(r.ratio)
        reached = float(d["t"][-1]) >= PATCH_T_CHECK - 1e-12
        # FallingPatch2D.summary values (run's own scale, at 0.4/sqrt(lambda) s) -> full scale;
        # empty when the run ends before (interpolation would clamp to the last sample)
        v04 = _row_float(r, "v_interface_04") * sq if reached else math.nan
        ff04 = _row_float(r, "free_fall_04") * sq if reached else math.nan
        # the same comparison at the end of the run while the patch is still in free fall
        t_end = float(d["t"][-1])
        falling = t_end <= d["t_ff"]
        rows.append({"variant": _variant_title(sweep, r), "case": r.name, "law": r.law,
                     "ratio": r.ratio, "dx_m": r.dx, "v_04_fs_m_s": v04, "free_fall_04_fs_m_s": ff04,
                     "free_fall_error_04": _row_float(r, "free_fall_error_04") if reached
                     else math.nan, "t_end_fs_s": t_end,
                     "v_end_fs_m_s": float(d["v"][-1]) if falling else math.nan,
                     "free_fall_end_fs_m_s": -d["g"] * t_end if falling else math.nan,
                     "t_free_fall_fs_s": d["t_ff"], "v_touch_down_fs_m_s": -d["v_ff"]})
    d0 = _patch(sweep, runs, runs[0])
    tt = np.array([0.0, min(d0["t_ff"], t_max)])
    ax.plot(tt, -d0["g"] * tt, "k:", lw=1.2, label=r"free fall $-g\,t$")
    if d0["t_ff"] <= t_max:
        ax.axvline(d0["t_ff"], color="0.5", ls=":", lw=0.8)
    if t_max >= PATCH_T_CHECK:
        ax.axvline(PATCH_T_CHECK, color="0.7", ls="--", lw=0.8)
    ax.set_xlim(0.0, t_max)
    ax.set_xlabel(r"full-scale time $t_{fs} = t_{ms}\sqrt{\lambda}$  [s]")
    ax.set_ylabel(r"interface velocity $v\sqrt{\lambda}$  [m/s]")
    ax.set_title("Vertical velocity of the liquid's lower interface on the centre line, "
                 "full scale", fontsize=10)
    ax.grid(True, alpha=0.3)
    fig.legend(fontsize=7.5, loc="outside lower center", ncol=3)
    out = ['<p>Vertical velocity of the lowest liquid particle on the centre line (interface '
           'probe <code>centre_line</code>) at full scale (v<sub>ms</sub>&radic;&lambda; against '
           't<sub>ms</sub>&radic;&lambda;), with free fall &minus;g t up to its touch-down '
           '(dotted); dashed: t = 0.4 s, where the paper compares with free fall.</p>',
           figs.save_fig(fig, "patch_velocity", "interface velocity at full scale",
                         "Centre-line interface velocity (m/s) against full-scale time (s); "
                         "dotted: free fall.")]
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "patch_velocity")
    out.append("<p>Velocity at t = 0.4 s full scale (0.4/&radic;&lambda; at model scale, from "
               "<code>FallingPatch2D.summary</code>, times &radic;&lambda;) and its relative "
               "error against free fall, empty when the run ends earlier; for a run that ends "
               "before the free-fall touch-down, the velocity at its end and free fall "
               f'&minus;g t<sub>end</sub>. <a href="{_esc(rel)}">patch_velocity.csv</a>:</p>')
    cols = {"case": "case", "law": "law", "ratio": "\u03bb"}
    if sweep.axes:
        cols["variant"] = "variant"
    cols.update({"v_04_fs_m_s": "v(0.4 s) [m/s]",
                 "free_fall_04_fs_m_s": "free fall \u2212g\u00b70.4 s [m/s]",
                 "free_fall_error_04": "error vs free fall"})
    if table["v_end_fs_m_s"].notna().any():
        cols.update({"t_end_fs_s": "t end [s]", "v_end_fs_m_s": "v(t end) [m/s]",
                     "free_fall_end_fs_m_s": "free fall \u2212g t end [m/s]"})
    out.append(_html_table(table, cols, {"law": lambda v: LAW_LABEL.get(str(v), str(v)),
                                         "free_fall_error_04": _pct}))
    # R1 (light gas) against R2 (heavy gas), docs/METHOD.md §8.2: the heavy gas
    # decelerates the liquid before any compression (~40 cm/s at ~5 m/s),
    # its peak is ~30 % lower and its pulse longer.
    pairs = []
    for r1 in runs:
        if r1.law != "none" or str(r1.row["base_case"]) != "R1":
            continue
        r2 = next((r for r in runs if r.law == "none" and str(r.row["base_case"]) == "R2"
                   and _axes_key(sweep, r) == _axes_key(sweep, r1)), None)
        if r2 is None:
            continue
        a, b = _patch(sweep, runs, r1), _patch(sweep, runs, r2)
        t_r = a["rise"]
        v1 = float(np.interp(t_r, a["t"], a["v"]))
        v2 = float(np.interp(t_r, b["t"], b["v"])) if t_r <= b["t"][-1] else math.nan
        pairs.append({"variant": ", ".join(f"{_axis_name(x)} = {_fmt(r1.row.get(x))}"
                                           for x in sweep.axes),
                      "t_rise_R1_fs_s": t_r, "v_R1_m_s": v1, "v_R2_m_s": v2,
                      "dv_R2_minus_R1_m_s": v2 - v1, "peak_R1_Pa": a["peak"],
                      "peak_R2_Pa": b["peak"], "peak_ratio_R2_R1": b["peak"] / a["peak"],
                      "width_ratio_R2_R1": b["width"] / a["width"] if a["width"] > 0
                      else math.nan})
    if pairs:
        ptab = pd.DataFrame(pairs)
        rel = figs.save_csv(ptab, "patch_r1_r2")
        out.append("<p>Light (R1) against heavy gas (R2) at scale 1: velocity difference "
                   "v<sub>R2</sub> &minus; v<sub>R1</sub> at R1's rise time (paper: the heavy gas "
                   "decelerates the liquid earlier, &asymp; 40 cm/s at &asymp; 5 m/s), peak and "
                   "pulse-width ratios R2/R1 (paper: &asymp; 30 % lower peak, longer pulse). "
                   f'<a href="{_esc(rel)}">patch_r1_r2.csv</a>:</p>')
        cols = {"variant": "variant"} if sweep.axes else {}
        cols.update({"t_rise_R1_fs_s": "R1 rise time [s]", "v_R1_m_s": "v R1 [m/s]",
                     "v_R2_m_s": "v R2 [m/s]", "dv_R2_minus_R1_m_s": "v R2 \u2212 v R1 [m/s]",
                     "peak_ratio_R2_R1": "peak R2/R1", "width_ratio_R2_R1": "pulse width R2/R1"})
        out.append(_html_table(ptab, cols))
    return "\n".join(out)


def _snapshot_panel(ax, snap: dict, scene, dx: float, panel_in: float) -> None:
    """Gas and liquid particles of one snapshot at full scale on ``ax`` (the
    mirror image x -> -x added for a half-tank run)."""
    W = float(scene.get("geometry.tank_width"))
    H = float(scene.get("geometry.tank_height"))
    x, y, gas = snap["x"], snap["y"], snap["phase"] == snap["gas_id"]
    if scene.get("geometry.symmetry"):
        x, y, gas = np.concatenate((x, -x)), np.concatenate((y, y)), np.concatenate((gas, gas))
        ax.axvline(0.0, color="0.5", ls="--", lw=0.6)
    # marker about one particle spacing wide (points^2)
    s = max(0.05, (1.3 * dx / W * panel_in * 72.0) ** 2)
    for sel, c, lab in ((gas, _GAS_COLOUR, "gas"), (~gas, _LIQUID_COLOUR, "liquid")):
        ax.scatter(x[sel], y[sel], s=s, c=c, marker="s", linewidths=0, rasterized=True,
                   label=lab)
    ax.plot([-W / 2, W / 2, W / 2, -W / 2, -W / 2], [0, 0, H, H, 0], "k-", lw=0.8)
    ax.set_xlim(-W / 2 - 0.02 * W, W / 2 + 0.02 * W)
    ax.set_ylim(-0.02 * H, H + 0.02 * H)
    ax.set_aspect("equal")
    ax.set_xlabel("x  [m]")


def section_particles(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Paper Fig. 10 (docs/METHOD.md §8.2): particles of the scale-1 runs at the
    snapshot nearest the pressure peak and at the last one, full tank."""
    sel = _scale_one(sweep, runs)
    if not sel:
        return None
    out = ["<p>Particles of the scale-1 runs (gas light, liquid dark) at the stored snapshot "
           "nearest the time of the bottom-pressure peak and at the last snapshot. Half-tank "
           "runs (symmetry plane at x = 0, dashed) are drawn with their mirror image x &rarr; "
           "&minus;x, so the full tank is shown. The snapshots are those the run stored "
           "(<code>output.snapshot_every</code>); the peak is seldom exactly on one.</p>"]
    rows = []
    for r in sel:
        d = _patch(sweep, runs, r)
        st = d["snapshot_time"]
        if st.size == 0:
            continue
        k_peak = int(np.argmin(np.abs(st - d["t_peak"])))
        picks = [(k_peak, "nearest the peak"), (st.size - 1, "last")]
        fig = figs.figure(8.0, 3.9)
        axs = fig.subplots(1, 2, sharey=True)
        p0 = r.p0
        for ax, (k, what) in zip(axs, picks):
            snap = _patch_snapshot(sweep, r, k)
            _snapshot_panel(ax, snap, r.scene, r.dx, 3.6)
            liq = snap["phase"] != snap["gas_id"]
            pmax = float(np.max(snap["p"][liq]) - p0) if np.any(liq) else math.nan
            ax.set_title(f"t = {st[k]:.3f} s ({what})", fontsize=9)
            rows.append({"case": r.name, "variant": _variant_title(sweep, r), "snapshot": k,
                         "which": what, "t_s": float(st[k]), "t_peak_s": d["t_peak"],
                         "n_gas": int(np.count_nonzero(~liq)), "n_liquid": int(np.count_nonzero(liq)),
                         "max_liquid_gauge_Pa": pmax})
        axs[0].set_ylabel("y  [m]")
        handles, labels = axs[0].get_legend_handles_labels()
        fig.legend(handles, labels, fontsize=7.5, loc="outside lower center", ncol=2,
                   markerscale=max(1.0, 4.0 / math.sqrt(max(handles[0].get_sizes()[0], 1e-3)))
                   if handles else 1.0)
        title = _variant_title(sweep, r)
        fig.suptitle(f"{title}: particles (dx = {r.dx:g} m, {r.row.get('n_particles', '')} "
                     "particles" + (", half tank mirrored" if r.scene.get("geometry.symmetry")
                                    else "") + ")", fontsize=10)
        out.append(figs.save_fig(fig, f"patch_particles_{_slug(r.name)}",
                                 f"{title} particle snapshots",
                                 f"{_esc(title)}: gas and liquid particles at t = "
                                 f"{st[picks[0][0]]:.3f} s (nearest the peak at "
                                 f"{d['t_peak']:.3f} s) and at t = {st[-1]:.3f} s."))
    if not rows:
        return '<p class="note">No particle snapshots stored.</p>'
    rel = figs.save_csv(pd.DataFrame(rows), "patch_snapshots")
    out.append(f'<p>Snapshots shown, with the largest liquid gauge pressure in each: '
               f'<a href="{_esc(rel)}">patch_snapshots.csv</a>.</p>')
    return "\n".join(out)


def section_filling(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Void cavities and conservation (docs/METHOD.md §3.3, §8.2; the paper's SPH-flow failure
    mode in the breaking-wave case): minimum filling ratio against full-scale
    time, phase-mass error, gas inside the liquid and trapped under it."""
    from sphimpact.workflow.analysis import phase_mass_errors
    runs = _ordered_patch_runs(sweep, runs)
    fig = figs.figure(8.0, 4.0)
    ax = fig.add_subplot()
    rows = []
    gidx = _group_indices(sweep, runs)
    t_max = 0.0
    drawn = 0
    for r in runs:
        d = _patch(sweep, runs, r)
        rec = {"variant": _variant_title(sweep, r), "case": r.name, "law": r.law,
               "ratio": r.ratio, "dx_m": r.dx}
        f = d["filling"]
        if f is not None and np.any(np.isfinite(f)):
            st = _patch_style(r, gidx[_variant_key(sweep, r)])
            ax.plot(d["t"], f, st["ls"], color=st["color"], lw=min(st["lw"], 1.6),
                    label=_run_label(r))
            drawn += 1
            t_max = max(t_max, float(d["t"][-1]))
            k = int(np.nanargmin(f))
            below = np.flatnonzero(f < FILLING_THRESHOLD)
            rec.update(filling_min=float(f[k]), t_filling_min_fs_s=float(d["t"][k]),
                       t_below_threshold_fs_s=float(d["t"][below[0]]) if below.size else math.nan)
        else:
            rec.update(filling_min=math.nan, t_filling_min_fs_s=math.nan,
                       t_below_threshold_fs_s=math.nan)
        # void diagnostics (docs/METHOD.md §3.4; files from before they existed: NaN)
        vp, vf = d["void_particles"], d["void_fraction"]
        rec["void_particles_max"] = float(np.nanmax(vp)) if vp is not None else math.nan
        rec["void_fraction_max"] = (float(np.nanmax(np.abs(vf))) if vf is not None
                                    else math.nan)
        err = phase_mass_errors(d["mass"], d["phase_names"])
        for name, e in err.items():
            rec[f"mass_error_{name}"] = e
        rec["mass_error"] = max(err.values())
        rec["gas_in_liquid_end"] = _row_float(r, "gas_in_liquid_end")
        rec["gas_under_liquid_end"] = _row_float(r, "gas_under_liquid_end")
        # interface height at the end, model scale -> full scale (x lambda)
        rec["interface_height_end_fs_m"] = _row_float(r, "interface_height_end") * r.ratio
        rows.append(rec)
    out = ["<p>Filling ratio: the minimum over particles of the kernel sum "
           "&omega;<sub>i</sub>W<sub>ii</sub> + &Sigma;<sub>j</sub> &omega;<sub>j</sub>W<sub>ij</sub> "
           "(&asymp; 1 where the flow fills the kernel support; lower: a void cavity opens), "
           f"against full-scale time, with the threshold {FILLING_THRESHOLD:g} (dashed).</p>"]
    if drawn:
        ax.axhline(FILLING_THRESHOLD, color="k", ls="--", lw=1.0,
                   label=f"threshold {FILLING_THRESHOLD:g}")
        ax.set_xlim(0.0, t_max)
        ax.set_xlabel(r"full-scale time $t_{fs} = t_{ms}\sqrt{\lambda}$  [s]")
        ax.set_ylabel("minimum filling ratio  [\u2013]")
        ax.set_title("Minimum filling ratio (void-cavity indicator)", fontsize=10)
        ax.grid(True, alpha=0.3)
        fig.legend(fontsize=7.5, loc="outside lower center", ncol=3)
        out.append(figs.save_fig(fig, "patch_filling", "minimum filling ratio",
                                 "Minimum filling ratio against full-scale time (s); dashed: "
                                 f"threshold {FILLING_THRESHOLD:g}."))
    else:
        out.append('<p class="note">No filling-ratio series stored in these runs.</p>')
    table = pd.DataFrame(rows)
    for c in ("gas_in_liquid_end", "gas_under_liquid_end"):
        if table[c].notna().all():
            table[c] = table[c].astype("int64")
    rel = figs.save_csv(table, "patch_filling")
    out.append("<p>Minimum filling ratio and when it first drops below the threshold; "
               "the largest number of void-flagged particles (away from walls and the interface, "
               "position divergence below 0.75 d) and the largest |void fraction| "
               "1 &minus; &Sigma;&omega;/(tank area) (docs/METHOD.md &sect;3.4); "
               "phase-mass error max<sub>t</sub> |m(t)/m(0) &minus; 1| (largest over the phases; "
               "per phase in the CSV); at the end of the run, gas particles inside the liquid "
               "bulk (<code>analysis.gas_in_liquid</code>: only liquid neighbours, away from the "
               "walls), gas particles trapped under the liquid on the centre line, and the "
               "height of the liquid's lower interface there (full scale). "
               f'<a href="{_esc(rel)}">patch_filling.csv</a>:</p>')
    out.append(_html_table(table, {"case": "case", "law": "law", "dx_m": "dx [m]",
                                   **({"variant": "variant"} if sweep.axes else {}),
                                   "filling_min": "min filling",
                                   "t_below_threshold_fs_s": f"first < {FILLING_THRESHOLD:g} [s]",
                                   "void_particles_max": "max void-flagged",
                                   "void_fraction_max": "max |void fraction|",
                                   "mass_error": "phase-mass error",
                                   "gas_in_liquid_end": "gas in liquid (end)",
                                   "gas_under_liquid_end": "gas under liquid (end)",
                                   "interface_height_end_fs_m": "interface height (end) [m]"},
                           {"law": lambda v: LAW_LABEL.get(str(v), str(v)),
                            "mass_error": lambda v: _fmt(v, 2),
                            "filling_min": lambda v: _fmt(v, 3)}))
    return "\n".join(out)


def section_convergence(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """docs/METHOD.md §8.2: 'at dx = 0.1 m the peak is not converged (paper: 10 ->
    2.5 cm still moving); convergence must be shown, not assumed' — the
    bottom-centre peak, its impulse and rise time against the resolution for
    runs that differ only by it (numerics.dx, or on graded lattices the
    finest [refine] box's spacing: common.resolution)."""
    from sphimpact.workflow.analysis import pulse_impulse
    groups = _convergence_groups(runs)
    if not groups:
        return None
    out = ["<p>Runs that differ only by their resolution: the particle spacing dx, or on a "
           "graded lattice the spacing of its finest refinement box (full-scale dx = "
           "dx<sub>ms</sub>&lambda; for model-scale runs). Left: bottom-centre gauge pressure "
           "around the impact at full scale; then the maximum gauge pressure, the impulse "
           "(&int; (p &minus; p<sub>0</sub>) dt over the pulse, above a quarter of its peak) "
           "and the rise time (first 10 % of the peak) against dx. No reference value exists: "
           "the change between successive resolutions is what the sweep shows.</p>"]
    rows = []
    notes = []
    for gi, grp in enumerate(groups):
        r0 = grp[0]
        data = [_patch(sweep, runs, r) for r in grp]
        for d in data:
            d["impulse"] = pulse_impulse(d["t"], d["gauge"], 0.0)
        finest = data[-1]
        graded = bool(r0.scene.data.get("refine", {}).get("dx"))
        what = "finest dx" if graded else "dx"
        fig = figs.figure(13.0, 3.6)
        tx, px, ix, qx = fig.subplots(1, 4, width_ratios=[1.5, 1.0, 1.0, 1.0])
        cmap = _cmap(len(grp))
        t_ff = data[0]["t_ff"]
        t_max = min(float(d["t"][-1]) for d in data)
        dx_fs = np.array([resolution(r) * r.ratio for r in grp])
        for k, (r, d) in enumerate(zip(grp, data)):
            tx.plot(d["t"], d["gauge"], color=cmap[k], lw=1.1, label=f"{what} = {dx_fs[k]:g} m")
        lo, hi = (max(0.0, t_ff - 0.1), min(t_max, t_ff + 0.15)) if t_max > t_ff - 0.1 \
            else (0.0, t_max)
        tx.set_xlim(lo, hi)
        if t_ff <= t_max:
            tx.axvline(t_ff, color="k", ls=":", lw=0.9)
        tx.set_xlabel("full-scale time [s]")
        tx.set_ylabel(r"gauge pressure $p - p_0$  [Pa]")
        tx.legend(fontsize=7)
        peaks = np.array([d["peak"] for d in data])
        imps = np.array([d["impulse"] for d in data])
        rises = np.array([d["rise"] for d in data])
        px.plot(dx_fs, peaks, "o-", color="C0")
        ix.plot(dx_fs, imps, "D-", color="C2")
        qx.plot(dx_fs, rises, "s-", color="C1")
        if t_ff <= t_max:
            qx.axhline(t_ff, color="k", ls=":", lw=0.9, label="free-fall touch-down")
            qx.legend(fontsize=7)
        px.set_ylabel("peak gauge pressure [Pa]")
        ix.set_ylabel("impulse [Pa s]")
        qx.set_ylabel("rise time [s]")
        for a in (px, ix, qx):
            a.set_xscale("log")
            a.set_xticks(dx_fs, [f"{v:g}" for v in dx_fs])
            a.minorticks_off()
            a.set_xlabel(f"full-scale {what}  [m]")
            a.invert_xaxis()
        for a in (tx, px, ix, qx):
            a.grid(True, which="both", alpha=0.3)
        title = _case_title(r0) + (f", graded lattice on dx = {r0.dx * r0.ratio:g} m" if graded
                                   else "")
        fig.suptitle(f"Convergence of the bottom-centre pulse: {title}", fontsize=10)
        for k, (r, d) in enumerate(zip(grp, data)):
            prev = data[k - 1] if k else None
            rows.append({"group": gi + 1, "base_case": str(r.row["base_case"]), "law": r.law,
                         "case": r.name, "dx_m": r.dx, "dx_fs_m": dx_fs[k],
                         "graded": graded,
                         "n_particles": r.row.get("n_particles"),
                         "n_steps": r.row.get("n_steps"),
                         "wall_time_s": r.row.get("wall_time_s"),
                         "peak_fs_Pa": d["peak"],
                         "t_peak_fs_s": d["t_peak"], "rise_time_fs_s": d["rise"],
                         "pulse_width_fs_s": d["width"], "impulse_fs_Pa_s": d["impulse"],
                         "peak_change_vs_coarser": (d["peak"] / prev["peak"] - 1.0
                                                    if prev else math.nan),
                         "impulse_change_vs_coarser": (d["impulse"] / prev["impulse"] - 1.0
                                                       if prev else math.nan),
                         # the rise time's shift in units of the finer run's pulse width
                         "rise_change_vs_coarser_widths": ((d["rise"] - prev["rise"]) / d["width"]
                                                           if prev else math.nan),
                         "peak_vs_finest": d["peak"] / finest["peak"] - 1.0,
                         "t_end_fs_s": float(d["t"][-1])})
        out.append(figs.save_fig(fig, f"patch_convergence_{gi + 1}",
                                 f"convergence of the pulse {title}",
                                 f"{_esc(title)}: bottom-centre gauge pressure (Pa) per "
                                 f"resolution around the impact, its maximum, impulse and rise "
                                 f"time against the full-scale {what} (m, finer to the right)."))
        change = peaks[-1] / peaks[-2] - 1.0
        ichange = imps[-1] / imps[-2] - 1.0
        verdict = ("within" if abs(change) <= PATCH_CONVERGED else "<b>not</b> within")
        notes.append(f"<li>{_esc(title)}: from {what} = {dx_fs[-2]:g} m to {dx_fs[-1]:g} m the "
                     f"peak changes by {_pct(change)} ({verdict} {100 * PATCH_CONVERGED:g} %), "
                     f"the impulse by {_pct(ichange)}, the rise time by "
                     f"{1e3 * (rises[-1] - rises[-2]):+.3g} ms "
                     f"({(rises[-1] - rises[-2]) / data[-1]['width']:+.2f} pulse widths), "
                     f"the time of the peak by {data[-1]['t_peak'] - data[-2]['t_peak']:+.3g} s.</li>")
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "patch_convergence")
    out.append("<ul>" + "".join(notes) + "</ul>")
    out.append(f'<p>Peak, impulse and rise time against the resolution '
               f'(<a href="{_esc(rel)}">patch_convergence.csv</a>):</p>')
    out.append(_html_table(table, {"case": "case", "law": "law",
                                   "dx_fs_m": "dx (finest) full scale [m]",
                                   "n_particles": "particles",
                                   "peak_fs_Pa": "peak p\u2212p\u2080 [Pa]",
                                   "t_peak_fs_s": "t peak [s]",
                                   "impulse_fs_Pa_s": "impulse [Pa s]",
                                   "rise_time_fs_s": "rise time [s]",
                                   "pulse_width_fs_s": "pulse width [s]",
                                   "peak_change_vs_coarser": "peak vs coarser",
                                   "impulse_change_vs_coarser": "impulse vs coarser",
                                   "peak_vs_finest": "peak vs finest"},
                           {"law": lambda v: LAW_LABEL.get(str(v), str(v)),
                            "peak_fs_Pa": _pa, "impulse_fs_Pa_s": lambda v: _fmt(v, 4),
                            "rise_time_fs_s": lambda v: _fmt(v, 4),
                            "peak_change_vs_coarser": _pct, "impulse_change_vs_coarser": _pct,
                            "peak_vs_finest": _pct}))
    return "\n".join(out)


def section_fields(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Paper Figs 8 and 13 (report/fields.py): gauge pressure and velocity
    magnitude of the scale-1 runs at FIELD_TIMES, interface drawn; and an
    animation of ANIMATION_WINDOW."""
    from sphimpact.report.fields import (animation, field_figure, frames_in, mirrored_snapshot,
                                         nearest, snapshot_times)
    sel = _scale_one(sweep, runs)
    if not sel:
        return None
    out = ["<p>Particles of the scale-1 runs coloured by gauge pressure p &minus; p0 (top; "
           "diverging colour maps centred on zero, <b>one scale for the liquid and one for the "
           "gas</b>: near the impact the gas pressures are far below the liquid's) and by "
           "velocity magnitude (bottom; again one scale per phase: the escaping gas is much "
           "faster than the liquid), at the stored snapshots nearest "
           + ", ".join(f"{t:g}" for t in FIELD_TIMES) + " s: gas squeezed out under the "
           "patch, the free-fall touch-down, the bottom-pressure peak and the gas jets after "
           "it. The black line is the gas&ndash;liquid interface (0.5 contour of the liquid "
           "indicator). Half-tank runs are drawn with their mirror image. The lower part of the "
           "tank is shown.</p>"]
    for r in sel:
        path = sweep.path / str(r.row["file"])
        st = snapshot_times(path)
        if st.size == 0:
            continue
        sym = bool(r.scene.get("geometry.symmetry"))
        W = float(r.scene.get("geometry.tank_width"))
        H = float(r.scene.get("geometry.tank_height"))
        top = min(H, float(r.scene.get("geometry.drop_height"))
                  + float(r.scene.get("geometry.patch_height")) + 1.5)
        box = (-0.5 * W, 0.5 * W, 0.0, top)
        title = _variant_title(sweep, r)
        ks = nearest(st, FIELD_TIMES)
        snaps = [mirrored_snapshot(path, k, sym) for k in ks]
        when = ", ".join(f"{st[k]:.3f}" for k in ks)
        out.append(field_figure(
            figs, f"patch_fields_{_slug(r.name)}", snaps, r.p0, box, r.dx,
            f"{title}: gauge pressure (top) and speed (bottom), dx = {r.dx:g} m",
            f"{_esc(title)}: gauge pressure and velocity magnitude at t = {when} s, "
            "liquid and gas on separate colour scales, interface in black.",
            f"{title} pressure and velocity fields"))
        window = frames_in(st, ANIMATION_WINDOW, ANIMATION_FRAMES)
        if len(window) >= 2:
            out.append(animation(figs, f"patch_animation_{_slug(r.name)}", path, window, r.p0,
                                 box, r.dx, sym, f"{title}: impact"))
    return "\n".join(out) if len(out) > 1 else '<p class="note">No particle snapshots stored.</p>'


def section_cost(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Peak, impulse and rise time against the finest run, against wall time."""
    return section_cost_finest(sweep, runs, figs, PATCH_COST_METRICS)
