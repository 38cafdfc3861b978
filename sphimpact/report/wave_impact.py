"""Report sections of the breaking-wave impact with an entrapped gas pocket
(docs/METHOD.md §8.6, §5.4), everything at full scale: model-scale
(1:lambda) runs are Froude-scaled back (docs/METHOD.md §4): times x
sqrt(lambda), lengths x lambda, gauge pressures x lambda rho_l,fs/rho_l,ms,
frequencies / sqrt(lambda), the wall impulse per unit width (a pressure
times a height times a time) x lambda^2.5 rho_l,fs/rho_l,ms.

* pocket and wall pressure traces per variant (scale 1, PFS and CFS
  together, as the paper's Fig. 10 for the patch), with the Bagnold-type
  model (``WaveImpact2D.reference_model``) of each run;
* Froude scaling: each model-scale run against its scale-1 run (CFS should
  equal it, PFS has a stiffer pocket: higher Froude-scaled frequency and
  peak), the model's prediction of the same ratio beside it;
* pressure maxima along the wall height and the wall impulse;
* resolution: runs that differ only by dx, the change between the two
  finest (acceptance: 5 % on the first pocket peak and the impulse);
* pressure and velocity fields near the wall (paper Figs 8, 13) of the
  scale-1 runs, and an animation of the closure and first compression;
* the void diagnostics (report/gas_pocket.py section_void).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from sphimpact.report.builder import Sweep
from sphimpact.report.common import (LAW_LABEL, LAW_ORDER, _convergence_groups, _esc, _Figures, _fmt,
                                     _html_table, _pct, _slug, _variant_key, _variant_title)

#: Full-scale instants of the field pictures, s: just before closure, the
#: first pocket maximum, the first expansion below p0, the second maximum
#: (default scene at dx = 0.125 m: closure ~50 ms, maxima ~0.14 and ~0.56 s).
FIELD_TIMES = (0.04, 0.14, 0.34, 0.56)
#: Full-scale window of the animation, s, and its largest frame count.
ANIMATION_WINDOW = (0.0, 0.6)
ANIMATION_FRAMES = 16
#: Relative change between the two finest dx below which a quantity is converged.
CONVERGED = 0.05


def _series(sweep: Sweep, run) -> dict:
    """The run's pocket and wall series at full scale, its summary and its
    model (cached on the run)."""
    if "wave" in run.cache:
        return run.cache["wave"]
    from sphimpact.io.store import read_run
    from sphimpact.theory import to_full_scale_pressure, to_full_scale_time
    from sphimpact.wave_theory import solve_pocket
    ds = read_run(sweep.path / str(run.row["file"]), load=False)
    try:
        lam = run.ratio
        rho = float(run.scene.data["phases"]["liquid"]["rho0"])   # the same at both scales
        fs_p = float(to_full_scale_pressure(1.0, lam, rho, rho))
        fs_t = float(to_full_scale_time(1.0, lam))
        t = np.asarray(ds["time"].values, dtype=float)
        d = {"t": t * fs_t, "lam": lam, "fs_p": fs_p, "fs_t": fs_t,
             "pocket": (np.asarray(ds["pocket_pressure"].values, dtype=float) - run.p0) * fs_p,
             "wall": (np.asarray(ds["wall_pressure"].values, dtype=float) - run.p0) * fs_p,
             "z": np.asarray(ds["gauge_height"].values, dtype=float) * lam}
        ref = run.scene.case.reference_model(run.scene, ds)
        s = run.scene.case.summary(ds, run.scene, model=ref)
    finally:
        ds.close()
    d["summary"] = s
    d["model"] = None
    if ref is not None and "pocket_closed_at" in s:
        sol = solve_pocket(ref, max(float(t[-1]) - s["pocket_closed_at"], 1e-9), n=1501)
        d["model"] = ((sol.t + s["pocket_closed_at"]) * fs_t, (sol.p - run.p0) * fs_p)
    run.cache["wave"] = d
    return d


def _fs(run, d: dict) -> dict:
    """The run's summary figures at full scale."""
    s = d["summary"]
    fs_t, fs_p, lam = d["fs_t"], d["fs_p"], d["lam"]

    def get(key, scale=1.0, offset=0.0):
        v = s.get(key)
        return (float(v) - offset) * scale if v is not None else math.nan

    p0 = run.p0
    out = {"case": run.name, "law": run.law, "ratio": lam, "dx_fs_m": run.dx * lam,
           "closure_fs_s": get("pocket_closed_at", fs_t),
           "arrival_fs_s": get("crest_arrival_time", fs_t),
           "pocket_peak_fs_Pa": get("pocket_p_max", fs_p, p0),
           "model_peak_fs_Pa": get("ref_p_max", fs_p, p0),
           "period_fs_s": get("first_period", fs_t),
           "model_period_fs_s": get("ref_period", fs_t),
           "wall_peak_fs_Pa": get("wall_pressure_max", fs_p, p0),
           "wall_min_fs_Pa": get("wall_pressure_min", fs_p, p0),
           "liquid_min_fs_Pa": get("liquid_p_min", fs_p, p0),
           # (pressure x height x time)
           "impulse_fs_Ns_m": get("wall_impulse", fs_p * lam * fs_t),
           "impulse_pulse_fs_Ns_m": get("wall_impulse_pulse", fs_p * lam * fs_t),
           "pocket_impulse_fs_Pa_s": get("pocket_impulse", fs_p * fs_t),
           "void_particles_max": s.get("void_particles_max", math.nan),
           "filling_min": s.get("filling_min", math.nan)}
    out["peak_error"] = out["pocket_peak_fs_Pa"] / out["model_peak_fs_Pa"] - 1.0
    out["period_error"] = out["period_fs_s"] / out["model_period_fs_s"] - 1.0
    return out


def _groups(sweep: Sweep, runs: list) -> list:
    """Runs by variant (base case and axis values), each scale 1, PFS, CFS."""
    groups = {}
    for r in runs:
        groups.setdefault(_variant_key(sweep, r), []).append(r)
    return [sorted(g, key=lambda r: LAW_ORDER.get(r.law, 9)) for g in groups.values()]


_STYLE = {"none": ("-", 1.8), "pfs": ("--", 1.3), "cfs": (":", 2.2)}


def section_traces(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    runs = [r for r in runs if "pocket" in _series(sweep, r)]
    if not runs:
        return None
    out = ["<p>Pocket gauge pressure (volume-weighted mean over the entrapped gas, from "
           "closure) and the wall gauge with the largest scale-1 maximum, at full scale: "
           "model-scale runs Froude-scaled back (t &times; &radic;&lambda;, p &minus; p0 "
           "&times; &lambda;). Thin grey: the Bagnold-type model of each run (docs/METHOD.md "
           "&sect;5.4), started from its own pocket at closure. Complete Froude scaling (CFS) "
           "should lie on scale 1; partial (PFS, atmospheric p0 at model scale) has a stiffer "
           "pocket.</p>"]
    rows = []
    for grp in _groups(sweep, runs):
        data = [_series(sweep, r) for r in grp]
        g_ref = int(np.nanargmax(np.nanmax(data[0]["wall"], axis=1)))
        fig = figs.figure(8.5, 5.4)
        ax_p, ax_w = fig.subplots(2, 1, sharex=True)
        for r, d in zip(grp, data):
            ls, lw = _STYLE.get(r.law, ("-", 1.0))
            lab = LAW_LABEL.get(r.law, r.law) + ("" if r.law == "none" else f" 1:{r.ratio:g}")
            ax_p.plot(d["t"], d["pocket"] / 1e3, ls, lw=lw, label=lab)
            ax_w.plot(d["t"], d["wall"][g_ref] / 1e3, ls, lw=lw)
            if d["model"] is not None:
                ax_p.plot(d["model"][0], d["model"][1] / 1e3, color="0.55", lw=0.8)
            rows.append(_fs(r, d))
        ax_p.set_ylabel("pocket  p \u2212 p0  [kPa]")
        ax_w.set_ylabel(f"wall at z = {data[0]['z'][g_ref]:.2f} m  [kPa]")
        ax_w.set_xlabel("full-scale time  [s]")
        for ax in (ax_p, ax_w):
            ax.axhline(0.0, color="0.5", lw=0.6)
            ax.grid(True, alpha=0.3)
        title = _variant_title(sweep, grp[0])
        fig.suptitle(f"{title}: pocket and wall pressure at full scale", fontsize=10)
        fig.legend(fontsize=7.5, loc="outside lower center", ncol=4)
        out.append(figs.save_fig(fig, f"wave_traces_{_slug(title)}",
                                 f"{title} pocket and wall pressure",
                                 f"{_esc(title)}: pocket and wall gauge pressure (kPa) against "
                                 "full-scale time (s); grey: the pocket model of each run."))
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "wave_summary")
    out.append("<p>Per run, at full scale: pocket closure and crest-tip arrival, the first "
               "pocket maximum and the first period (between the first two maxima) against "
               "the model, the largest wall gauge pressure, the wall impulse per unit width "
               "(&int;&int; p &minus; p0 dz dt over the gauges and the run), the lowest "
               "wall gauge pressure and the lowest liquid particle pressure in the snapshots "
               "(gauge: below &minus;p0 is tension, which real water would not hold: there "
               "is no cavitation model, docs/METHOD.md &sect;8.6), void-flagged "
               f'particles and the minimum filling ratio. <a href="{_esc(rel)}">'
               "wave_summary.csv</a>:</p>")
    out.append(_html_table(table, {
        "case": "case", "law": "law", "dx_fs_m": "dx [m]", "closure_fs_s": "closure [s]",
        "pocket_peak_fs_Pa": "pocket peak [Pa]", "peak_error": "vs model",
        "period_fs_s": "period [s]", "model_period_fs_s": "model [s]",
        "period_error": "vs model", "wall_peak_fs_Pa": "wall peak [Pa]",
        "wall_min_fs_Pa": "wall min [Pa]", "liquid_min_fs_Pa": "liquid min [Pa]",
        "impulse_fs_Ns_m": "impulse [N s/m]",
        "impulse_pulse_fs_Ns_m": "over the pocket pulse [N s/m]",
        "pocket_impulse_fs_Pa_s": "pocket impulse [Pa s]",
        "void_particles_max": "void flags",
        "filling_min": "min filling"},
        {"law": lambda v: LAW_LABEL.get(str(v), str(v)), "peak_error": _pct,
         "period_error": _pct}))
    return "\n".join(out)


def section_scaling(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Each model-scale run against the scale-1 run of its variant."""
    rows = []
    for grp in _groups(sweep, runs):
        base = [r for r in grp if r.law == "none"]
        if not base:
            continue
        b = base[0]
        db = _series(sweep, b)
        fb = _fs(b, db)
        for r in grp:
            if r.law == "none":
                continue
            d = _series(sweep, r)
            f = _fs(r, d)
            row = {"case": r.name, "law": r.law, "ratio": r.ratio, "scale1": b.name}
            same = d["t"].shape == db["t"].shape and np.allclose(d["t"], db["t"], rtol=1e-9,
                                                                  atol=0.0)
            if same:        # the same steps: compare the traces sample by sample
                pw = np.nanmax(np.abs(db["wall"]))
                row["wall_trace_diff"] = float(np.nanmax(np.abs(d["wall"] - db["wall"])) / pw)
                pp = np.nanmax(np.abs(db["pocket"]))
                row["pocket_trace_diff"] = float(np.nanmax(np.abs(d["pocket"] - db["pocket"]))
                                                 / pp)
            for k, lab in (("pocket_peak_fs_Pa", "peak"), ("period_fs_s", "period"),
                           ("impulse_fs_Ns_m", "impulse"), ("wall_peak_fs_Pa", "wall_peak")):
                row[f"{lab}_ratio"] = f[k] / fb[k]
            row["model_peak_ratio"] = f["model_peak_fs_Pa"] / fb["model_peak_fs_Pa"]
            row["model_period_ratio"] = f["model_period_fs_s"] / fb["model_period_fs_s"]
            rows.append(row)
    if not rows:
        return None
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "wave_scaling")
    return "\n".join([
        "<p>Model-scale runs Froude-scaled back, divided by their scale-1 run: first pocket "
        "peak (gauge), first period, wall impulse and wall peak; beside them the same ratio "
        "of the two runs' pocket models. CFS scales the sound speeds and p0 too, so its run "
        "is the scale-1 run in other units: the traces, sample by sample (the same steps), "
        "differ by round-off only (acceptance 1e-6 of the trace's range). PFS keeps the "
        "atmospheric p0 and the sound speeds: at 1:&lambda; the gas is relatively &lambda; "
        "times stiffer, the Froude-scaled period shorter and the peak different "
        f'(the compressibility bias). <a href="{_esc(rel)}">wave_scaling.csv</a>:</p>',
        _html_table(table, {"case": "case", "law": "law", "ratio": "\u03bb",
                            "scale1": "scale-1 run", "pocket_trace_diff": "pocket trace diff",
                            "wall_trace_diff": "wall trace diff", "peak_ratio": "peak ratio",
                            "model_peak_ratio": "model", "period_ratio": "period ratio",
                            "model_period_ratio": "model", "impulse_ratio": "impulse ratio",
                            "wall_peak_ratio": "wall peak ratio"},
                    {"law": lambda v: LAW_LABEL.get(str(v), str(v)),
                     "pocket_trace_diff": lambda v: _fmt(v, 2),
                     "wall_trace_diff": lambda v: _fmt(v, 2)})])


def section_wall(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    runs = [r for r in runs if "wall" in _series(sweep, r)]
    if not runs:
        return None
    fig = figs.figure(6.5, 5.0)
    ax = fig.add_subplot()
    rows = []
    for k, r in enumerate(runs):
        d = _series(sweep, r)
        pmax = np.nanmax(d["wall"], axis=1)
        ls, lw = _STYLE.get(r.law, ("-", 1.0))
        ax.plot(pmax / 1e3, d["z"], ls, color=f"C{k % 10}", lw=lw, marker=".", ms=4,
                label=r.name)
        for z, p in zip(d["z"], pmax):
            rows.append({"case": r.name, "law": r.law, "gauge_height_fs_m": z,
                         "p_max_fs_Pa": p})
    ax.set_xlabel("maximum gauge pressure at full scale  [kPa]")
    ax.set_ylabel("gauge height at full scale  [m]")
    ax.grid(True, alpha=0.3)
    fig.legend(fontsize=7.5, loc="outside lower center", ncol=4)
    rel = figs.save_csv(pd.DataFrame(rows), "wave_wall_maxima")
    return "\n".join([
        "<p>Largest gauge pressure of each wall gauge over the run, at full scale, against "
        "the gauge height: the crest's impact at the top of the pocket and the pocket's "
        "pressure below it. The wall impulse per unit width is in the table of the first "
        f'section. <a href="{_esc(rel)}">wave_wall_maxima.csv</a>.</p>',
        figs.save_fig(fig, "wave_wall_maxima", "wall pressure maxima along the height",
                      "Maximum gauge pressure (kPa) of each wall gauge against its height (m), "
                      "full scale.")])


def section_resolution(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    groups = _convergence_groups(runs)
    if not groups:
        return None
    rows = []
    for grp in groups:
        prev = None
        for r in grp:
            f = _fs(r, _series(sweep, r))
            row = {"case": r.name, "law": r.law, "dx_fs_m": f["dx_fs_m"],
                   "pocket_peak_fs_Pa": f["pocket_peak_fs_Pa"],
                   "impulse_fs_Ns_m": f["impulse_fs_Ns_m"],
                   "impulse_pulse_fs_Ns_m": f["impulse_pulse_fs_Ns_m"],
                   "pocket_impulse_fs_Pa_s": f["pocket_impulse_fs_Pa_s"],
                   "period_fs_s": f["period_fs_s"],
                   "period_error": f["period_error"],
                   "wall_time_s": float(r.row.get("wall_time_s", math.nan)),
                   "n_particles": r.row.get("n_particles")}
            if prev is not None:
                for k in ("pocket_peak_fs_Pa", "pocket_impulse_fs_Pa_s", "impulse_fs_Ns_m",
                          "impulse_pulse_fs_Ns_m", "period_fs_s"):
                    row[f"{k}_change"] = row[k] / prev[k] - 1.0
                row["converged"] = bool(abs(row["pocket_peak_fs_Pa_change"]) < CONVERGED
                                        and abs(row["impulse_fs_Ns_m_change"]) < CONVERGED)
            rows.append(row)
            prev = row
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "wave_resolution")
    return "\n".join([
        "<p>Runs that differ only by the particle spacing, coarsest first: first pocket peak "
        "(gauge), the pocket's pressure impulse (p &minus; p0 over its first compression, from "
        "its closure until it falls back below p0), the wall impulse (over the run, and over "
        "that pulse) and the first period at full scale, each with its change from the "
        "next coarser run; converged: peak and impulse within "
        f"{CONVERGED:.0%} (the issue's acceptance between the two finest). Wall time on "
        f'this machine, compile excluded. <a href="{_esc(rel)}">wave_resolution.csv</a>:</p>',
        _html_table(table, {"case": "case", "dx_fs_m": "dx [m]", "n_particles": "particles",
                            "pocket_peak_fs_Pa": "pocket peak [Pa]",
                            "pocket_peak_fs_Pa_change": "change",
                            "pocket_impulse_fs_Pa_s": "pocket impulse [Pa s]",
                            "pocket_impulse_fs_Pa_s_change": "change",
                            "impulse_fs_Ns_m": "impulse [N s/m]",
                            "impulse_fs_Ns_m_change": "change",
                            "impulse_pulse_fs_Ns_m": "over the pulse [N s/m]",
                            "impulse_pulse_fs_Ns_m_change": "change",
                            "period_fs_s": "period [s]",
                            "period_error": "vs model", "converged": "converged",
                            "wall_time_s": "wall [s]"},
                    {"pocket_peak_fs_Pa_change": _pct, "impulse_fs_Ns_m_change": _pct,
                     "impulse_pulse_fs_Ns_m_change": _pct,
                     "pocket_impulse_fs_Pa_s_change": _pct,
                     "period_error": _pct, "wall_time_s": lambda v: _fmt(v, 3)})])


def section_fields(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    from sphimpact.report.fields import (animation, field_figure, frames_in, merge_into_gas,
                                         mirrored_snapshot, nearest, snapshot_times)
    sel = [r for r in runs if r.law == "none"]
    if not sel:
        return None
    out = ["<p>Particles of the scale-1 runs near the impacted wall, coloured by gauge "
           "pressure p &minus; p0 (top; diverging maps centred on zero, one scale for the "
           "liquid and one for the gas) and by speed (bottom; one scale per phase), at the "
           "stored snapshots nearest " + ", ".join(f"{t:g}" for t in FIELD_TIMES) + " s: the "
           "crest closing on the wall, the pocket's first compression, its expansion below "
           "p0 and the second compression. Black: the gas&ndash;liquid interface (the "
           "entrapped gas is a phase of its own after closure, drawn with the gas).</p>"]
    for r in sel:
        path = sweep.path / str(r.row["file"])
        st = snapshot_times(path)
        if st.size == 0:
            continue
        L = float(r.scene.get("geometry.length"))
        top = min(float(r.scene.get("geometry.height")),
                  float(r.scene.get("geometry.crest_top")) + 1.5)
        box = (L - 1.25 * top, L, 0.0, top)
        title = _variant_title(sweep, r)
        ks = nearest(st, FIELD_TIMES)
        snaps = [merge_into_gas(mirrored_snapshot(path, k, False)) for k in ks]
        out.append(field_figure(
            figs, f"wave_fields_{_slug(r.name)}", snaps, r.p0, box, r.dx,
            f"{title}: gauge pressure (top) and speed (bottom), dx = {r.dx:g} m",
            f"{_esc(title)}: gauge pressure and speed at t = "
            + ", ".join(f"{st[k]:.3f}" for k in ks) + " s, liquid and gas on separate colour "
            "scales, interface in black.", f"{title} pressure and velocity fields"))
        window = frames_in(st, ANIMATION_WINDOW, ANIMATION_FRAMES)
        if len(window) >= 2:
            out.append(animation(figs, f"wave_animation_{_slug(r.name)}", path, window, r.p0,
                                 box, r.dx, False, f"{title}: closure and first oscillation"))
    return "\n".join(out) if len(out) > 1 else '<p class="note">No particle snapshots stored.</p>'


__all__ = ["section_traces", "section_scaling", "section_wall", "section_resolution",
           "section_fields"]
