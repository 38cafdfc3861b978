"""Report sections: the cost of accuracy, when a case was run with several
numerical settings: |peak error| against the semi-analytic reference
(``scene.case.reference``) against wall time (log-log), with the Pareto
front (:func:`sphimpact.report.common.pareto_front`) and the cheapest run
meeting 1 % and 5 % (:func:`sphimpact.report.common.cheapest_meeting`);
where there is no exact reference (the 2D impacts), the differences of
several metrics from the group's finest run (:func:`section_cost_finest`).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from sphimpact.config.refine import finest_spacing
from sphimpact.report.builder import Sweep
from sphimpact.report.common import (_case_title, _cmap, _esc, _Figures, _first_pos,
                                     _fmt, _html_table, _pct, _setting_label, _varying_numerics,
                                     cheapest_meeting, pareto_front)

#: Tolerances on |peak error| the section answers for.
TOLERANCES = (0.01, 0.05)


#: Markers of the numerical settings in the cost figures (colour: dx).
MARKS = "osD^vP*Xph<>"


def _plot_cost(ax, tab: pd.DataFrame, error: str, cmap: dict) -> pd.DataFrame:
    """Scatter ``tab[error]`` against wall time (colour: ``cmap[dx_m]``, marker:
    setting), the tolerances as dotted lines and the Pareto front (column
    ``pareto_<error>`` or ``pareto``) as a red step line; returns the front's rows,
    fastest first."""
    settings = []
    for st in tab["setting"]:
        if st not in settings:
            settings.append(st)
    for s_i, st in enumerate(settings):
        sub = tab[tab["setting"] == st]
        ax.scatter(sub["wall_time_s"], sub[error], s=42, c=[cmap[d] for d in sub["dx_m"]],
                   marker=MARKS[s_i % len(MARKS)], edgecolors="k", linewidths=0.5, zorder=3)
        ax.scatter([], [], s=42, color="0.75", marker=MARKS[s_i % len(MARKS)],
                   edgecolors="k", linewidths=0.5, label=st or "SPH runs (colour: dx)")
    col = f"pareto_{error}" if f"pareto_{error}" in tab else "pareto"
    fr = tab[tab[col]].sort_values(["wall_time_s", error], kind="mergesort")
    if not fr.empty:
        ax.step(fr["wall_time_s"], fr[error], where="post", color="C3", lw=1.3,
                label="Pareto front", zorder=2)
        ax.scatter(fr["wall_time_s"], fr[error], s=130, facecolors="none",
                   edgecolors="C3", linewidths=1.3, zorder=4)
    for tol in TOLERANCES:
        ax.axhline(tol, color="0.4", ls=":", lw=0.9)
        ax.annotate(f"{100 * tol:g} %", xy=(1.0, tol), xycoords=("axes fraction", "data"),
                    xytext=(-4, 2), textcoords="offset points", ha="right", fontsize=8,
                    color="0.3")
    return fr


def section_cost(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """|peak error| against wall time, Pareto front, cheapest run meeting 1 % / 5 %."""
    groups = {}
    for r in runs:
        groups.setdefault((str(r.row["base_case"]), r.law, r.physics()), []).append(r)
    groups = [sorted(g, key=lambda r: int(r.row["_pos"])) for g in groups.values()
              if len({(r.dx, r.numerics()) for r in g}) >= 2]
    if not groups:
        return None
    groups.sort(key=_first_pos)
    vary = _varying_numerics(runs)
    out = ["<p>What accuracy costs: |relative first-peak error| (against the semi-analytic "
           "piston peak) against the run's wall time (time stepping only, the JIT compile "
           "time <code>compile_time_s</code> excluded; measured on the machine that ran the "
           "sweep, under its load at the time). A run is on the Pareto front when no other run "
           "is both faster and more accurate (errors equal to 4 digits count as equal).</p>"]
    front_rows = []
    for gi, grp in enumerate(groups):
        r0 = grp[0]
        title = _case_title(r0)
        tab = pd.DataFrame([{"case": r.name, "dx_m": r.dx,
                             "setting": _setting_label(r, vary) if vary else "",
                             "wall_time_s": float(r.row.get("wall_time_s", math.nan)),
                             "abs_peak_error": abs(float(r.row.get("peak_error", math.nan))),
                             "peak_error": float(r.row.get("peak_error", math.nan)),
                             "n_steps": r.row.get("n_steps"), "n_particles": r.row.get("n_particles"),
                             "n_pairs": r.row.get("n_pairs"),
                             "particle_steps_per_s": r.row.get("particle_steps_per_s")}
                            for r in grp])
        tab.loc[~(tab["wall_time_s"] > 0), "wall_time_s"] = math.nan
        tab["pareto"] = pareto_front(tab["wall_time_s"], tab["abs_peak_error"])
        fig = figs.figure(10.0, 5.2)
        ax = fig.add_subplot()
        dx_vals = sorted({r.dx for r in grp}, reverse=True)
        cmap = dict(zip(dx_vals, _cmap(len(dx_vals))))
        fr = _plot_cost(ax, tab, "abs_peak_error", cmap)
        for d in dx_vals:
            ax.scatter([], [], s=42, color=cmap[d], edgecolors="k", linewidths=0.5,
                       label=f"dx = {d:g} m")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time (compile excluded)  [s]")
        ax.set_ylabel("|first-peak error| vs semi-analytic  [\u2013]")
        ax.set_title(f"Accuracy against cost: {title}, {len(grp)} runs", fontsize=10)
        ax.grid(True, which="both", alpha=0.25)
        for tol in TOLERANCES:
            best = cheapest_meeting(tab, tol, robust=True)
            if best is not None:
                ax.annotate(f"cheapest \u2264 {100 * tol:g} %\nat every finer dx",
                            xy=(best["wall_time_s"], best["abs_peak_error"]),
                            xytext=(12, -30) if tol == TOLERANCES[0] else (4, -60),
                            textcoords="offset points", fontsize=7.5, color="C3",
                            arrowprops=dict(arrowstyle="->", color="C3", lw=0.8))
        fig.legend(fontsize=7, loc="outside right upper")
        out.append(figs.save_fig(fig, f"cost_{gi + 1}", f"peak error against wall time {title}",
                                 f"{_esc(title)}: |relative first-peak error| against wall time "
                                 "(s), log-log; colour = dx, marker = numerical setting; red: "
                                 "Pareto front."))
        lines = []
        for tol in TOLERANCES:
            lines.append("<li>" + _tolerance_answer(tab, tol) + "</li>")
        out.append("<ul>" + "".join(lines) + "</ul>")
        for rec in fr.to_dict("records"):
            front_rows.append({"group": title, **{k: rec[k] for k in (
                "case", "dx_m", "setting", "wall_time_s", "abs_peak_error", "peak_error",
                "n_steps", "n_particles", "n_pairs", "particle_steps_per_s")}})
        out.append(f"<p>Pareto front of {_esc(title)} (fastest first):</p>")
        out.append(_html_table(fr, {"case": "case", "dx_m": "dx [m]", "setting": "setting",
                                    "wall_time_s": "wall time [s]",
                                    "abs_peak_error": "|peak error|", "n_steps": "steps",
                                    "n_particles": "particles"},
                               {"abs_peak_error": _pct, "wall_time_s": lambda v: _fmt(v, 3)}))
    rel = figs.save_csv(pd.DataFrame(front_rows), "pareto_front")
    out.append(f'<p>Pareto front(s) as CSV: <a href="{_esc(rel)}">pareto_front.csv</a>.</p>')
    return "\n".join(out)


def _run_words(rec) -> str:
    return (f"<b>{_esc(rec['case'])}</b> (dx = {_fmt(rec['dx_m'])} m"
            + (f", {_esc(rec['setting'])}" if rec["setting"] else "")
            + f"): |error| {_pct(rec['abs_peak_error'])}, wall time {_fmt(rec['wall_time_s'], 3)} s, "
            f"{int(rec['n_steps'])} steps, {int(rec['n_particles'])} particles")


def _tolerance_answer(tab: pd.DataFrame, tol: float) -> str:
    head = f"|error| &le; {100 * tol:g} %: "
    best = cheapest_meeting(tab, tol)
    if best is None:
        b = tab.sort_values(["abs_peak_error", "case"], kind="mergesort").iloc[0]
        return (head + f"<b>no run</b> meets it (most accurate: {_esc(b['case'])}, "
                f"{_pct(b['abs_peak_error'])} in {_fmt(b['wall_time_s'], 3)} s).")
    text = head + "cheapest run " + _run_words(best) + "."
    robust = cheapest_meeting(tab, tol, robust=True)
    if robust is not None and robust["case"] == best["case"]:
        return text + " Its setting stays within the tolerance at every finer dx of the sweep."
    same = tab[(tab["setting"].astype(str) == str(best["setting"])) & (tab["dx_m"] < best["dx_m"])]
    if not same.empty:
        text += (f" <i>Not converged:</i> the same setting at finer dx has |error| up to "
                 f"{_pct(same['abs_peak_error'].max())}, a cancellation at the coarse dx.")
    if robust is None:
        return text + " No setting stays within the tolerance at every finer dx."
    return text + (" Cheapest setting that stays within it at this and every finer dx: "
                   + _run_words(robust) + ".")


# --------------------------------------------------------------------------
# cost of accuracy against the finest run (no exact reference: the 2D impacts)


def effective_dx(run) -> float:
    """The finest spacing of a run: numerics.dx, or its finest refinement box's."""
    return float(finest_spacing(run.scene.data))


def finest_run(runs: list):
    """The reference of a cost group: the smallest effective spacing; at equal
    spacing a uniform lattice before a graded one, then the smallest CFL number
    (the smallest time error), then campaign order."""
    return min(runs, key=lambda r: (effective_dx(r), effective_dx(r) < r.dx,
                                    float(r.scene.get("numerics.cfl")), int(r.row["_pos"])))


def _graded_label(run) -> str:
    boxes = run.scene.data.get("refine", {}).get("dx") or []
    return "graded, box dx " + "/".join(f"{float(d):g}" for d in boxes) + " m" if boxes else ""


def section_cost_finest(sweep: Sweep, runs: list, figs: _Figures, metrics) -> str | None:
    """Differences from the finest run against wall time, one panel per metric.

    ``metrics``: (index column, label, kind) with kind "rel" (value / reference
    - 1) or ("width", column): |difference| in units of the reference's
    ``column`` (e.g. a rise time against the pulse width). Runs are grouped by
    scaling law and physics (whatever their case names: a campaign may list
    each setting as a case of its own), the [refine] boxes counting as
    numerics; a group needs two runs of different spacing or setting."""
    groups = {}
    for r in runs:
        phys = tuple(kv for kv in r.physics() if not kv[0].startswith("refine."))
        groups.setdefault((r.law, phys), []).append(r)
    groups = [sorted(g, key=lambda r: int(r.row["_pos"])) for g in groups.values()
              if len({(r.dx, r.numerics(), _graded_label(r)) for r in g}) >= 2]
    if not groups:
        return None
    groups.sort(key=_first_pos)
    vary = _varying_numerics(runs)
    out = []
    rows_all = []
    titles = set()
    for gi, grp in enumerate(groups):
        ref = finest_run(grp)
        # the group's base case, or its scene kind where every setting is a case
        # of its own (the reference's own name is in the figure title); the
        # reference's name where that label is another group's already
        base = str(ref.row["base_case"])
        title = _case_title(ref, ref.kind if base == ref.name else base)
        if title in titles:
            title = _case_title(ref, ref.name)
        titles.add(title)
        recs = []
        for r in grp:
            setting = ", ".join(x for x in ((_setting_label(r, vary) if vary else ""),
                                            _graded_label(r)) if x)
            rec = {"case": r.name, "dx_m": r.dx, "dx_finest_m": effective_dx(r),
                   "setting": setting, "wall_time_s": float(r.row.get("wall_time_s", math.nan)),
                   "n_steps": r.row.get("n_steps"), "n_particles": r.row.get("n_particles"),
                   "particle_steps_per_s": r.row.get("particle_steps_per_s"),
                   "reference": r is ref}
            for col, _label, kind in metrics:
                v = float(r.row.get(col, math.nan))
                v_ref = float(ref.row.get(col, math.nan))
                rec[col] = v
                if kind == "rel":
                    rec[f"diff_{col}"] = v / v_ref - 1.0
                else:
                    rec[f"diff_{col}"] = (v - v_ref) / float(ref.row.get(kind[1], math.nan))
                rec[f"abs_diff_{col}"] = abs(rec[f"diff_{col}"])
            recs.append(rec)
        tab = pd.DataFrame(recs)
        tab.loc[~(tab["wall_time_s"] > 0), "wall_time_s"] = math.nan
        others = ~tab["reference"]
        for col, _label, _kind in metrics:
            front = np.zeros(len(tab), dtype=bool)
            front[others.to_numpy()] = pareto_front(tab.loc[others, "wall_time_s"],
                                                    tab.loc[others, f"abs_diff_{col}"])
            tab[f"pareto_abs_diff_{col}"] = front
        fig = figs.figure(5.0 * len(metrics) + 2.5, 4.6)
        axes = np.atleast_1d(fig.subplots(1, len(metrics), sharex=True))
        dx_vals = sorted({d for d in tab["dx_m"]}, reverse=True)
        cmap = dict(zip(dx_vals, _cmap(len(dx_vals))))
        sub = tab[others]
        for ax, (col, label, _kind) in zip(axes, metrics):
            _plot_cost(ax, sub, f"abs_diff_{col}", cmap)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("wall time (compile excluded)  [s]")
            ax.set_ylabel(f"|{label}|")
            ax.grid(True, which="both", alpha=0.25)
        handles, labels = axes[0].get_legend_handles_labels()
        for d in dx_vals:
            handles.append(axes[0].scatter([], [], s=42, color=cmap[d], edgecolors="k",
                                           linewidths=0.5))
            labels.append(f"dx = {d:g} m")
        fig.legend(handles, labels, fontsize=7, loc="outside right upper")
        fig.suptitle(f"Difference from the finest run ({ref.name}) against cost: {title}",
                     fontsize=10)
        out.append(figs.save_fig(
            fig, f"cost_finest_{gi + 1}", f"differences from the finest run against wall time "
            f"{title}", f"{_esc(title)}: |difference from {_esc(ref.name)}| against wall time "
            "(s), log-log, per metric; colour = the coarse dx, marker = numerical setting "
            "(a graded lattice is its own setting); red: Pareto front; dotted: 1 % and 5 %."))
        lines = []
        for col, label, _kind in metrics:
            best = cheapest_meeting(sub, 0.05, error=f"abs_diff_{col}")
            lines.append(f"<li>{_esc(label)} within 5 %: " + (
                f"cheapest {_esc(best['case'])} ({_pct(best[f'diff_{col}'])}, "
                f"{_fmt(best['wall_time_s'], 3)} s, {int(best['n_particles'])} particles)"
                if best is not None else "no run") + "</li>")
        out.append(f"<p>Reference: <b>{_esc(ref.name)}</b> ({_fmt(ref.row.get('wall_time_s'), 3)}"
                   f" s, {int(ref.row.get('n_particles'))} particles), the finest run of the "
                   "group; it is not a converged solution, so these are differences from the "
                   "best run at hand, the part of the error the coarser runs add.</p>")
        out.append("<ul>" + "".join(lines) + "</ul>")
        cols = {"case": "case", "dx_m": "dx [m]", "dx_finest_m": "finest dx [m]",
                "setting": "setting", "n_particles": "particles", "n_steps": "steps",
                "wall_time_s": "wall time [s]"}
        fmts = {"wall_time_s": lambda v: _fmt(v, 3)}
        for col, label, _kind in metrics:
            cols[f"diff_{col}"] = label
            fmts[f"diff_{col}"] = _pct
        out.append(_html_table(tab, cols, fmts))
        rows_all += [{"group": title, **rec} for rec in tab.to_dict("records")]
    rel = figs.save_csv(pd.DataFrame(rows_all), "cost_finest")
    out.append(f'<p>All runs with their differences and Pareto flags as CSV: '
               f'<a href="{_esc(rel)}">cost_finest.csv</a>.</p>')
    return "\n".join(out)
