"""Report sections of the 2D entrapped gas pocket (docs/METHOD.md §8.5, §5.2):

* pocket radius and pressure against time, over the 2D Rayleigh-Plesset
  model started from each run's own initial areas
  (``GasPocket2D.reference_model``), with the first maximum of the radius,
  the pocket pressure there and the period (``GasPocket2D.summary``);
* the worst error over three cycles against the resolution, per initial
  pocket pressure and per remedy (none, the cavitation floor, the liquid's
  low-dissipation flux);
* the pocket's shape: the largest relative amplitude of its surface modes
  against time (``gas_pocket_2d.shape_modes``), beside the linear theory's
  growth of a mode seeded at rest (``pocket_theory.pocket_shape_mode``): where
  the radial model stops describing the later cycles;
* snapshots coloured by gauge pressure and speed (report/fields.py), the
  quarter model drawn with its mirror images, per initial pressure for its
  finest run at the model's turning points;
* void diagnostics: void-flagged particles, the global volume balance and
  the minimum filling ratio against time (any kind's runs: the wave impact
  uses it too).
"""
from __future__ import annotations


import numpy as np
import pandas as pd

from sphimpact.report.builder import Sweep
from sphimpact.report.common import _esc, _Figures, _html_table


def _run_colours(n: int) -> list:
    """n distinguishable line colours: tab10 up to 10 runs, tab20 beyond."""
    from matplotlib import colormaps
    cmap = colormaps["tab10" if n <= 10 else "tab20"]
    return [cmap(k % cmap.N) for k in range(n)]


#: The void diagnostics a run records (docs/METHOD.md §3.4); filling_min_bulk
#: (away from walls and the interface) is absent from older runs.
VOID_SERIES = ("void_particles", "void_fraction", "filling_min", "filling_min_bulk")


def _series(sweep: Sweep, run) -> dict:
    """The run's pocket and void series, its summary and, for a gas-pocket run with
    snapshots, its shape series (snapshot times, largest eps_n over the modes;
    ``gas_pocket_2d.shape_modes``): one read of the file (the summary reads the
    snapshots too), cached on the run."""
    if "pocket" in run.cache:
        return run.cache["pocket"]
    from sphimpact.io.store import read_run
    ds = read_run(sweep.path / str(run.row["file"]))
    d = {v: np.asarray(ds[v].values, dtype=float)
         for v in ("time", "pocket_radius", "pocket_pressure") + VOID_SERIES if v in ds}
    d["ref"] = run.scene.case.reference_model(run.scene, ds)
    d["summary"] = run.scene.case.summary(ds, run.scene)
    d["shape"] = None
    if "pocket_radius" in ds and "volume" in ds and "snapshot_time" in ds:
        from sphimpact.cases.gas_pocket_2d import shape_modes
        t, _, eps = shape_modes(ds, run.scene.get("geometry.symmetry"))
        d["shape"] = (t, eps.max(axis=1))
    run.cache["pocket"] = d
    return d


def _void_series(sweep: Sweep, run) -> dict:
    """The run's void diagnostics against time (cached on the run; any kind)."""
    if "void" in run.cache:
        return run.cache["void"]
    if "pocket" in run.cache:
        d = run.cache["pocket"]
    else:
        from sphimpact.io.store import read_run
        ds = read_run(sweep.path / str(run.row["file"]), load=False)
        try:
            d = {v: np.asarray(ds[v].values, dtype=float)
                 for v in ("time",) + VOID_SERIES if v in ds}
        finally:
            ds.close()
    run.cache["void"] = d
    return d


def section_pocket(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    from sphimpact.pocket_theory import solve
    runs = [r for r in runs if "pocket_radius" in _series(sweep, r)]
    if not runs:
        return None
    fig = figs.figure(8.0, 5.6)
    ax_r, ax_p = fig.subplots(2, 1, sharex=True)
    rows = []
    colours = _run_colours(len(runs))
    for k, r in enumerate(runs):
        d = _series(sweep, r)
        colour = colours[k]
        ref = solve(d["ref"], float(d["time"][-1]), n=1501)
        ax_r.plot(d["time"], d["pocket_radius"], color=colour, lw=1.6, label=f"{r.name} (SPH)")
        ax_r.plot(ref.t, ref.R, color=colour, ls="--", lw=1.0, label=f"{r.name} (model)")
        ax_p.plot(d["time"], d["pocket_pressure"] / 1e3, color=colour, lw=1.6)
        ax_p.plot(ref.t, ref.p_gas / 1e3, color=colour, ls="--", lw=1.0)
        rows.append({"case": r.name, "dx_m": r.dx, **d["summary"]})
    ax_p.axhline(runs[0].p0 / 1e3, color="0.5", lw=0.8, ls=":")
    ax_r.set_ylabel("pocket radius  [m]")
    ax_p.set_ylabel("pocket pressure  [kPa]")
    ax_p.set_xlabel("time  [s]")
    for ax in (ax_r, ax_p):
        ax.grid(True, alpha=0.3)
    fig.legend(fontsize=7.5, loc="outside lower center", ncol=4)
    out = ["<p>Equivalent radius &radic;(A/&pi;) of the pocket gas area A (full disc) and its "
           "volume-weighted mean pressure, SPH (solid) against the 2D Rayleigh&ndash;Plesset "
           "model (dashed) started from the run's own initial pocket and liquid areas; dotted: "
           "p0. The pocket expands below p0 and recompresses.</p>",
           figs.save_fig(fig, "pocket_cycles", "pocket radius and pressure",
                         "Pocket radius and pressure against time: SPH (solid), "
                         "Rayleigh&ndash;Plesset model (dashed).")]
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "pocket_summary")
    out.append(f'<p>First maximum of the radius, the pocket pressure there and the period '
               f'(back at the first minimum), against the model; then the worst error over '
               f'the first three complete cycles (the model is lossless: the errors grow with '
               f'the scheme\'s damping, cycle by cycle): '
               f'<a href="{_esc(rel)}">pocket_summary.csv</a>.</p>')
    out.append(_html_table(table, {"case": "case", "dx_m": "dx [m]", "R_max": "R max [m]",
                                   "ref_R_max": "model [m]", "R_max_error": "error",
                                   "p_pocket_min": "p at R max [Pa]",
                                   "ref_p_pocket_min": "model [Pa]",
                                   "p_pocket_min_error": "error", "period": "period [s]",
                                   "ref_period": "model [s]", "period_error": "error",
                                   "cycles": "cycles", "R_max_error_worst": "R max worst",
                                   "p_pocket_min_error_worst": "p worst",
                                   "period_error_worst": "period worst"}))
    return "\n".join(out)


def remedies(scene) -> list[str]:
    """The anti-void / anti-damping remedies a gas-pocket scene uses."""
    liquid = scene.data["phases"]["liquid"]
    names = [n for key, n in (("p_cavitation", "cavitation floor"),
                              ("dissipation_limiter", "low dissipation")) if key in liquid]
    if scene.data["numerics"].get("wall_muscl", False):
        names.append("MUSCL wall pairs")
    return names


def remedy(scene) -> str:
    """The remedies as one label ("none" without any)."""
    return " + ".join(remedies(scene)) or "none"


def _pressure_ratio(run) -> float:
    """The run's initial pocket pressure in units of its p0."""
    return run.scene.get("pocket.pressure") / run.p0


_WORST = (("R_max_error_worst", "R max", "-"), ("p_pocket_min_error_worst", "p at R max", "--"),
          ("period_error_worst", "period", ":"))


def section_pocket_convergence(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    rows = []
    for r in runs:
        s = _series(sweep, r).get("summary", {})
        if s.get("cycles", 0) < 1:
            continue
        rows.append({"pocket_p0": _pressure_ratio(r), "remedy": remedy(r.scene),
                     "dx_m": r.dx, "cycles": s["cycles"],
                     **{k: s[k] for k, _, _ in _WORST},
                     **{k: v for k, v in s.items() if k.startswith("cycle") and
                        k.endswith("_error")}})
    if not rows:
        return None
    table = pd.DataFrame(rows).sort_values(["pocket_p0", "remedy", "dx_m"])
    pressures = sorted(table["pocket_p0"].unique())
    remedies = sorted(table["remedy"].unique())
    fig = figs.figure(3.0 * len(pressures) + 1.5, 3.8)
    from matplotlib.ticker import NullFormatter
    axs = np.atleast_1d(fig.subplots(1, len(pressures), sharey=True))
    labelled = set()
    for ax, pr in zip(axs, pressures):
        for k, rem in enumerate(remedies):
            g = table[(table["pocket_p0"] == pr) & (table["remedy"] == rem)]
            if g.empty:
                continue
            for key, lab, ls in _WORST:
                name = f"{rem}: {lab}"
                ax.loglog(g["dx_m"], 100 * np.abs(g[key]), color=f"C{k}", ls=ls, marker="o",
                          ms=3.5, label=None if name in labelled else name)
                labelled.add(name)
        dxs = sorted(table.loc[table["pocket_p0"] == pr, "dx_m"].unique())
        ax.set_xticks(dxs, [f"{v:g}" for v in dxs])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title(f"{pr:g} p0", fontsize=9)
        ax.set_xlabel("dx  [m]")
        ax.grid(True, which="both", alpha=0.3)
    axs[0].set_ylabel("worst |error| over the cycles  [%]")
    fig.legend(fontsize=7, loc="outside lower center", ncol=3)
    rel = figs.save_csv(table, "pocket_convergence")
    cols = {"pocket_p0": "pocket [p0]", "remedy": "remedy", "dx_m": "dx [m]", "cycles": "cycles"}
    for c in range(1, 4):
        for key, lab in (("R_max", "R max"), ("p_pocket_min", "p"), ("period", "period")):
            if f"cycle{c}_{key}_error" in table:
                cols[f"cycle{c}_{key}_error"] = f"cycle {c}: {lab}"
    return "\n".join([
        "<p>The worst error against the lossless Rayleigh&ndash;Plesset model over the "
        "complete cycles of each run (up to three), against the particle spacing, per initial "
        "pocket pressure; colour: the remedy (none; the liquid's cavitation floor, "
        "docs/METHOD.md &sect;3.6; the liquid's low-dissipation Riemann flux, &sect;2.3; "
        "MUSCL states on the wall and symmetry-plane pairs, &sect;3.2); "
        "solid: the largest radius, dashed: the pocket pressure there, dotted: the period.</p>",
        figs.save_fig(fig, "pocket_convergence", "pocket errors against resolution",
                      "Worst error over three cycles against dx, per pocket pressure and "
                      "remedy."),
        f'<p>Cycle by cycle: <a href="{_esc(rel)}">pocket_convergence.csv</a>.</p>',
        _html_table(table, cols)])


def _shape_series(sweep: Sweep, run):
    """(snapshot times, largest eps_n over the modes) of a gas-pocket run, or None."""
    if "shape" not in run.cache:
        run.cache["shape"] = _series(sweep, run).get("shape")
    return run.cache["shape"]


#: The shape table's summary columns and their headers.
SHAPE_COLUMNS = {"shape_initial": "initial", "shape_initial_mode": "n",
                 **{k: v for c in (1, 2, 3) for k, v in
                    ((f"cycle{c}_shape_max", f"cycle {c}"), (f"cycle{c}_shape_mode", "n"))},
                 **{f"cycle{c}_outer_shape_max": f"outer {c}" for c in (1, 2, 3)},
                 "R_max_error_worst": "R max worst", "p_pocket_min_error_worst": "p worst"}

#: Modes whose linear growth the shape section draws (METHOD §5.2): the pocket's
#: surface, and one of the liquid's outer surface.
SHAPE_THEORY_MODES = (4, 8, 16)
OUTER_THEORY_MODE = 16


def section_pocket_shape(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    from sphimpact.pocket_theory import pocket_shape_mode
    runs = [r for r in runs if "pocket_radius" in _series(sweep, r)
            and _shape_series(sweep, r) is not None]
    if not runs:
        return None
    pressures = sorted({_pressure_ratio(r) for r in runs})
    fig = figs.figure(8.0, 6.0)
    ax_s, ax_t = fig.subplots(2, 1, sharex=True)
    rows = []
    colours = _run_colours(len(runs))
    for k, r in enumerate(runs):
        t, e = _shape_series(sweep, r)
        ax_s.semilogy(t, np.maximum(e, 1e-6), color=colours[k], lw=1.2, label=r.name)
        s = _series(sweep, r)["summary"]
        rows.append({"case": r.name, "dx_m": r.dx,
                     **{key: s[key] for key in SHAPE_COLUMNS if key in s}})
    t_end = max(float(_shape_series(sweep, r)[0][-1]) for r in runs)
    for k, pr in enumerate(pressures):
        run = next(r for r in runs if _pressure_ratio(r) == pr)
        pk = _series(sweep, run)["ref"]
        for ls, n in zip(("-", "--", ":"), SHAPE_THEORY_MODES):
            m = pocket_shape_mode(pk, n, t_end, n_out=3001)
            ax_t.semilogy(m.t, np.maximum(np.abs(m.a), 1e-3), color=f"C{k % 10}", ls=ls, lw=1.0,
                          label=f"{pr:g} p0, n = {n}")
        m = pocket_shape_mode(pk, OUTER_THEORY_MODE, t_end, n_out=3001, surface="outer")
        ax_t.semilogy(m.t, np.maximum(np.abs(m.a), 1e-3), color=f"C{k % 10}", ls="-.", lw=1.4,
                      label=f"{pr:g} p0, outer, n = {OUTER_THEORY_MODE}")
    ax_s.axhline(1.0, color="0.5", lw=0.8, ls=":")
    ax_s.set_ylabel("SPH: largest |a_n|/R", fontsize=8)
    ax_t.set_ylabel("model: |a_n(t)|/a_n(0)", fontsize=8)
    ax_t.set_xlabel("time  [s]")
    for ax in (ax_s, ax_t):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6.5, ncol=3)
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "pocket_shape")
    return "\n".join([
        "<p>The radial motion is unstable to the surface's shape modes r = R + a_n cos n&theta; "
        "(docs/METHOD.md &sect;5.2: a&#776; + 2(R&#775;/R)a&#775; &minus; (n &minus; 1)(R&#776;/R)a "
        "= 0, the cylindrical form of Plesset's equation): they grow wherever the gas "
        "accelerates the liquid outwards, at the start and at every recompression. Top: the "
        "largest relative amplitude |a_n|/R (n = 2&ndash;16; the quarter model's even modes) "
        "of each run's pocket, from the pocket gas' harmonic moments in the snapshots "
        "(above 1 no longer an amplitude: pocket gas far outside the circle, the pocket "
        "broken up or its gas carried into the liquid). Bottom: the model's growth of modes seeded at "
        "rest, per initial pocket pressure (dash-dot: the liquid's outer surface, "
        "b&#776; + 2(S&#775;/S)b&#775; + (n + 1)(S&#776;/S)b = 0, unstable where the disc's "
        "motion is braked; the table's &lsquo;outer&rsquo; columns measure it as the pocket's). "
        "The lossless radial model describes a cycle only while both surfaces are still "
        "near-circular.</p>",
        figs.save_fig(fig, "pocket_shape", "pocket shape modes",
                      "Largest relative shape-mode amplitude of the SPH pocket (top) and the "
                      "linear theory's growth of a mode seeded at rest (bottom)."),
        f'<p><a href="{_esc(rel)}">pocket_shape.csv</a>:</p>',
        _html_table(table, {"case": "case", "dx_m": "dx [m]", **SHAPE_COLUMNS})])


#: Instants of the field figures, in periods of the model: the start, the first largest
#: radius, the first recompression, the second largest radius, the third.
FIELD_PERIODS = (0.0, 0.5, 1.0, 1.5, 2.5)


def _field_runs(runs: list) -> list:
    """Per initial pocket pressure, its finest run (ties: the most remedies)."""
    best = {}
    for r in runs:
        key = round(_pressure_ratio(r), 6)
        rank = (r.dx, -len(remedies(r.scene)))
        if key not in best or rank < best[key][0]:
            best[key] = (rank, r)
    return [best[k][1] for k in sorted(best)]


def section_pocket_fields(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    from sphimpact.pocket_theory import solve
    from sphimpact.report.fields import (field_figure, merge_into_gas, mirrored_snapshot,
                                         nearest, snapshot_times)
    runs = [r for r in runs if "pocket_radius" in _series(sweep, r)]
    out = []
    for r in _field_runs(runs):
        path = sweep.path / str(r.row["file"])
        st = snapshot_times(path)
        if st.size == 0:
            continue
        pk = _series(sweep, r)["ref"]
        ref = solve(pk, max(float(st[-1]), 1e-9))
        half = float(pk.S(ref.R_max)) + 0.5 if np.isfinite(ref.R_max) else float(pk.S0) + 0.5
        quarter = r.scene.get("geometry.symmetry") == "quarter"
        wanted = [f * ref.period for f in FIELD_PERIODS if f * ref.period <= st[-1] + 1e-9]
        ks = nearest(st, wanted)
        snaps = [merge_into_gas(mirrored_snapshot(path, k, quarter, quarter)) for k in ks]
        when = ", ".join(f"{st[k]:.3f}" for k in ks)
        name = "pocket_fields_" + "".join(c if c.isalnum() else "_" for c in r.name)
        out.append(field_figure(
            figs, name, snaps, r.p0, (-half, half, -half, half), r.dx,
            f"{r.name}: gauge pressure (top) and speed (bottom), dx = {r.dx:g} m",
            f"{_esc(r.name)}: gauge pressure and speed at t = {when} s (the model's start, "
            "largest radius, recompression, ...), liquid and gas on separate colour scales, "
            "interface in black.", f"{r.name} pressure and velocity fields"))
    if not out:
        return None
    return "\n".join(["<p>Particles of each initial pressure's finest run coloured by gauge "
                      "pressure p &minus; p0 (top; one diverging scale for the liquid, one for "
                      "the gases) and by speed (bottom), at the stored snapshots nearest the "
                      "model's turning points (0, &frac12;, 1, 1&frac12; and 2&frac12; "
                      "periods: start, largest radius, recompression, ...); the quarter model "
                      "is drawn with its mirror images, the pocket gas with the tank's gas. "
                      "Black: the gas&ndash;liquid interface. A pocket that breaks up (10 p0 "
                      "after its first recompression, docs/METHOD.md &sect;8.5) shows liquid "
                      "jets into it.</p>"] + out)


def section_void(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    runs = [r for r in runs if "void_particles" in _void_series(sweep, r)]
    if not runs:
        return None
    fig = figs.figure(8.0, 6.0)
    axs = fig.subplots(3, 1, sharex=True)
    rows = []
    colours = _run_colours(len(runs))
    for k, r in enumerate(runs):
        d = _void_series(sweep, r)
        for ax, v in zip(axs, ("void_particles", "void_fraction", "filling_min")):
            ax.plot(d["time"], d[v], color=colours[k], lw=1.2, label=r.name if v ==
                    "void_particles" else None)
        bulk = d.get("filling_min_bulk")
        if bulk is not None:
            axs[2].plot(d["time"], bulk, color=colours[k], lw=0.9, ls="--")
        rows.append({"case": r.name, "void_particles_max": float(np.nanmax(d["void_particles"])),
                     "void_fraction_max": float(np.nanmax(np.abs(d["void_fraction"]))),
                     "filling_min": float(np.nanmin(d["filling_min"])),
                     "filling_min_bulk": (float(np.nanmin(bulk)) if bulk is not None
                                          and np.isfinite(bulk).any() else np.nan)})
    for ax, lab in zip(axs, ("void-flagged particles", "void fraction", "min filling ratio")):
        ax.set_ylabel(lab, fontsize=8)
        ax.grid(True, alpha=0.3)
    axs[-1].set_xlabel("time  [s]")
    fig.legend(fontsize=7.5, loc="outside lower center", ncol=4)
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "pocket_void")
    return "\n".join([
        "<p>Void diagnostics (docs/METHOD.md &sect;3.4): particles away from walls and the "
        "interface whose position divergence is below 0.75 d (an incomplete neighbourhood: a "
        "hole), the void fraction 1 &minus; &Sigma;&omega;/(domain area) and the minimum "
        "filling ratio (solid: every particle; dashed: the particles away from walls and the "
        "interface, the bulk). A void cavity shows in all three.</p>",
        figs.save_fig(fig, "pocket_void", "void diagnostics",
                      "Void-flagged particles, void fraction and minimum filling ratio against "
                      "time."),
        f'<p><a href="{_esc(rel)}">pocket_void.csv</a>:</p>',
        _html_table(table, {"case": "case", "void_particles_max": "max flagged",
                            "void_fraction_max": "max |void fraction|",
                            "filling_min": "min filling",
                            "filling_min_bulk": "min bulk filling"})])


__all__ = ["section_pocket", "section_pocket_convergence", "section_pocket_shape",
           "section_pocket_fields", "section_void"]
