"""`sphimpact report`: an HTML page of figures and tables from sweep directories.

    sphimpact report DIR [DIR ...] [--out reports/NAME]

Each DIR is a sweep directory (``runs/<run_id>.nc`` + ``index.csv``, see
:mod:`sphimpact.sweep`). The report directory holds ``index.html`` (no
scripts, no external resources, every link relative), and per sweep a
sub-directory of PNG figures and CSV tables; no netCDF is copied.

Per sweep the page has, for the runs of each scene kind that has report
sections (:data:`KIND_SECTIONS`, dispatched on ``[scene] kind``; runs of
other kinds are listed in the cases table and named in a note):

gas_column_1d
    * Froude scaling (paper Fig. 4): per density pair, the scale-1, PFS and
      CFS bottom-pressure traces, the model-scale ones Froude-scaled back to
      full scale (:func:`sphimpact.analysis.full_scale`: t sqrt(lambda),
      (p - p0) lambda rho_l,fs/rho_l,ms), with the semi-analytic piston traces;
    * first peak (p - p0)/p0 against the impact number S (paper Fig. 5): SPH
      points and the piston-model curves (closed tube with the case's
      r = gas_above/gas_below, and open top), arrows scale 1 -> PFS;
    * convergence (paper Fig. 3) when runs differ only by dx: traces per dx
      with a zoom on the first crest, and |peak error| against dx (log-log)
      with the observed order (least-squares slope);
    * cost: |peak error| against wall time (log-log) with the Pareto front
      and the cheapest run meeting 1 % and 5 %, when a case was run with
      several numerical settings.

falling_patch_2d (PHYSICS.md §5, paper Table 2), everything at full scale
(model-scale runs Froude-scaled back):
    * bottom pressure (paper Figs 8-9): per variant group the bottom-centre
      gauge pressure with the free-fall touch-down; per run the peak, its
      time, rise time, pulse width and the dominant frequency after the
      first pulse (PFS1's gas-pocket oscillation);
    * interface velocity on the centre line (paper Fig. 7) against free fall
      -g t, v at 0.4 s, and R2 - R1 at R1's rise time with the peak and
      pulse-width ratios;
    * particles (paper Fig. 10) of the scale-1 runs at the snapshot nearest
      the peak and the last one, half tanks mirrored;
    * minimum filling ratio (void cavities), phase-mass error, gas in and
      under the liquid at the end;
    * convergence of the peak and its time with dx, when runs differ only
      by dx.

Every kind gets the cases table (``cases.csv``): S, first peak, its time, the
semi-analytic peak and the relative error (as in index.csv, computed by
:func:`sphimpact.analysis.summary`), wall time, steps, particles.

Determinism: the CSV tables (and the page) depend only on the sweep
directories: rows in a fixed order, floats in a fixed format, no dates. PNGs
are saved without the Software/date metadata.

The report is built in a temporary directory next to ``--out`` and renamed
over it at the end (an older report there is replaced; a directory that is
not a report is refused).
"""
from __future__ import annotations

import html
import math
import os
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import InputError

__all__ = ["build_report", "check_sweep_dir", "default_out", "pareto_front", "observed_order",
           "cheapest_meeting", "meets_at_finer", "cases_table", "KIND_SECTIONS"]

#: Float format of every CSV table (fixed, so rebuilds are byte-identical).
FLOAT_FORMAT = "%.6g"
DPI = 100
LAW_ORDER = {"none": 0, "pfs": 1, "cfs": 2}
LAW_LABEL = {"none": "scale 1", "pfs": "PFS", "cfs": "CFS"}
TOLERANCES = (0.01, 0.05)

# index.csv columns written by campaign.Run.parameters() and analysis.summary();
# every other column (except printed_*) is a campaign axis label.
_INDEX_COLUMNS = {
    "case", "base_case", "law", "scale", "dx", "rho_gas", "c_gas", "gamma_gas", "p0",
    "rho_liquid", "c_liquid", "density_ratio", "impact_number", "run_id", "file", "status",
    "wall_time_s", "compile_time_s", "n_steps", "n_particles", "n_pairs", "effects",
    "particle_steps_per_s", "peak", "t_peak", "ref_peak", "ref_t_peak", "peak_error",
    "t_peak_error",
    # falling_patch_2d: analysis.patch_metrics
    "v_interface_04", "free_fall_04", "free_fall_error_04", "rise_time", "peak_gauge_Pa",
    "pulse_width", "interface_height_end", "gas_under_liquid_end", "gas_in_liquid_end",
    "filling_min", "mass_error",
}
_REQUIRED_COLUMNS = ("case", "base_case", "law", "run_id", "file", "status")
_NUMERICS = ("integrator", "riemann", "muscl", "limiter", "renormalization", "shifting",
             "cfl", "eta")


# --------------------------------------------------------------------------
# input


def check_sweep_dir(path) -> Path:
    """The sweep directory ``path`` (with its index.csv), else InputError naming it."""
    p = Path(path)
    if not p.is_dir():
        raise InputError(str(path), "no such directory; give a sweep directory "
                                    "(written by `sphimpact sweep --out DIR`)")
    if not (p / "index.csv").is_file():
        raise InputError(str(path), "not a sweep directory (no index.csv); give a directory "
                                    "written by `sphimpact sweep --out DIR`")
    return p


def _read_index(path: Path) -> pd.DataFrame:
    try:
        index = pd.read_csv(path / "index.csv", keep_default_na=True)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise InputError(str(path), f"cannot read index.csv ({exc}); rerun the sweep "
                                    "to rebuild it") from None
    missing = [c for c in _REQUIRED_COLUMNS if c not in index.columns]
    if missing:
        raise InputError(str(path), f"index.csv lacks the column(s) {', '.join(missing)}; "
                                    "rerun the sweep to rebuild it")
    return index


def default_out(dirs) -> Path:
    """reports/<name of the first sweep directory>."""
    return Path("reports") / Path(dirs[0]).resolve().name


def _check_out(out: Path, dirs) -> None:
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{out} is a file; give a directory for the report")
    if out.is_dir() and any(out.iterdir()) and not (out / "index.html").is_file():
        raise InputError("--out", f"{out} exists and is not a report directory (no index.html); "
                                  "choose another --out")
    ro = out.resolve()
    for d in dirs:
        rd = Path(d).resolve()
        if ro == rd or rd in ro.parents or ro in rd.parents:
            raise InputError("--out", f"{out} overlaps the sweep directory {d}; "
                                      "write the report elsewhere")
    parent = ro.parent
    while not parent.exists():
        parent = parent.parent
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError("--out", f"{parent} is not writable; choose another --out")


# --------------------------------------------------------------------------
# data


@dataclass
class RunData:
    """One stored run: its index row, scene and bottom-pressure trace."""
    row: dict
    scene: object
    time: np.ndarray
    pressure: np.ndarray      # absolute Pa, bottom probe
    p0: float
    scale: float
    law: str
    ref: object = None        # theory.GasColumnReference or None
    cache: dict = field(default_factory=dict, repr=False, compare=False)   # per-kind derived data

    @property
    def name(self) -> str:
        return str(self.row["case"])

    @property
    def kind(self) -> str:
        return self.scene.kind

    @property
    def ratio(self) -> float:
        return 1.0 / self.scale

    @property
    def dx(self) -> float:
        return float(self.scene.get("numerics.dx"))

    def numerics(self, exclude=()) -> tuple:
        num = self.scene.data["numerics"]
        items = [(k, num.get(k)) for k in _NUMERICS if k not in exclude]
        items.append(("effects", str(self.row.get("effects", ""))))
        return tuple(items)

    def physics(self) -> tuple:
        """Everything of the scene but numerics, output and the name, with the
        Froude-scaled quantities brought back to full scale where needed."""
        flat = []

        def walk(node, path):
            for k, v in node.items():
                p = path + (k,)
                if isinstance(v, dict):
                    walk(v, p)
                elif p[0] not in ("numerics", "output", "effects") and p != ("scene", "name"):
                    flat.append((".".join(p), repr(v)))
        walk(self.scene.data, ())
        return tuple(flat)


@dataclass
class Sweep:
    path: Path
    label: str
    index: pd.DataFrame
    axes: list
    runs: list = field(default_factory=list)          # RunData, complete runs
    failed: list = field(default_factory=list)        # case names
    pending: list = field(default_factory=list)       # case names

    def run_of(self, case):
        return next((r for r in self.runs if r.name == case), None)


def _probe_index(ds) -> int:
    names = [str(n) for n in ds["probe_name"].values] if "probe_name" in ds else []
    return names.index("bottom") if "bottom" in names else 0


def _load_run(sweep_dir: Path, row: dict) -> RunData:
    from .analysis import reference, scene_of
    from .store import read_run
    ds = read_run(sweep_dir / str(row["file"]), load=False)
    try:
        k = _probe_index(ds)
        t = np.asarray(ds["time"].values, dtype=float)
        p = np.asarray(ds["probe_pressure"].values[k], dtype=float)
        scene = scene_of(ds)
        p0 = float(ds.attrs["p0"])
        scale = float(ds.attrs.get("scale", scene.get("scene.scale", 1.0)))
        law = str(ds.attrs.get("scaling_law", "none"))
    finally:
        ds.close()
    ref = reference(scene)   # None for scenes without a semi-analytic reference
    return RunData(row, scene, t, p, p0, scale, law, ref)


def _label(path: Path, used: set) -> str:
    base = re.sub(r"[^A-Za-z0-9_.-]+", "_", path.resolve().name) or "sweep"
    label, k = base, 2
    while label in used:
        label, k = f"{base}_{k}", k + 1
    used.add(label)
    return label


def load_sweep(path: Path, label: str) -> Sweep:
    index = _read_index(path)
    # campaign axes: axis_<label> columns (older indexes: the bare labels)
    axes = [c for c in index.columns if c.startswith("axis_")] or [
        c for c in index.columns if c not in _INDEX_COLUMNS and not c.startswith("printed_")]
    sw = Sweep(path, label, index, axes)
    for row in index.to_dict("records"):
        status = str(row.get("status"))
        f = path / str(row["file"])
        if status == "failed":
            sw.failed.append(str(row["case"]))
        elif status != "complete" or not f.is_file():
            sw.pending.append(str(row["case"]))
        else:
            sw.runs.append(_load_run(path, row))
    return sw


# --------------------------------------------------------------------------
# pure helpers (unit-tested)


def pareto_front(cost, error, rtol: float = 1e-4) -> np.ndarray:
    """Mask of the points not dominated in both ``cost`` and ``error``.

    A point is dominated when another one has cost <= and error <= with at
    least one strictly smaller. Errors that agree to ``rtol`` (relative) count
    as equal, so a run that is slower for the same accuracy to 4 digits (e.g.
    another time integrator when the time error is negligible) is dominated.
    Points with a non-finite value are never on the front; identical points
    are both on it.
    """
    c = np.asarray(cost, dtype=float)
    e = np.asarray(error, dtype=float)
    ok = np.isfinite(c) & np.isfinite(e)
    front = ok.copy()
    for i in np.flatnonzero(ok):
        le = ok & (c <= c[i]) & (e <= e[i] + rtol * abs(e[i]))
        lt = (c < c[i]) | (e < e[i] - rtol * abs(e[i]))
        if np.any(le & lt):
            front[i] = False
    return front


def observed_order(dx, error) -> float:
    """Least-squares slope of log|error| against log dx (NaN with < 2 usable points)."""
    dx = np.asarray(dx, dtype=float)
    err = np.abs(np.asarray(error, dtype=float))
    ok = np.isfinite(dx) & np.isfinite(err) & (dx > 0) & (err > 0)
    if np.count_nonzero(ok) < 2 or len(np.unique(dx[ok])) < 2:
        return math.nan
    return float(np.polyfit(np.log(dx[ok]), np.log(err[ok]), 1)[0])


def meets_at_finer(table: pd.DataFrame, tol: float, error="abs_peak_error", setting="setting",
                   dx="dx_m") -> np.ndarray:
    """Mask of the runs whose error is <= tol at their dx and at every finer dx
    of the same setting in the table (a robust 'this setting is good enough
    from this resolution on', not a lucky cancellation at a coarse dx)."""
    err = table[error].to_numpy(dtype=float)
    d = table[dx].to_numpy(dtype=float)
    st = table[setting].astype(str).to_numpy()
    good = np.isfinite(err) & (err <= tol)
    out = np.zeros(len(table), dtype=bool)
    for i in range(len(table)):
        finer = (st == st[i]) & (d <= d[i])
        out[i] = bool(np.all(good[finer]))
    return out


def cheapest_meeting(table: pd.DataFrame, tol: float, cost="wall_time_s", error="abs_peak_error",
                     robust: bool = False):
    """The row of the cheapest run whose error is <= tol (ties: by case name),
    or None. ``robust``: only runs that also meet tol at every finer dx of
    their setting (:func:`meets_at_finer`)."""
    mask = np.array(np.isfinite(table[error]) & (table[error] <= tol) & np.isfinite(table[cost]))
    if robust:
        mask &= meets_at_finer(table, tol, error)
    ok = table[mask]
    if ok.empty:
        return None
    return ok.sort_values([cost, "case"], kind="mergesort").iloc[0]


# --------------------------------------------------------------------------
# formatting


def _fmt(v, digits=4) -> str:
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "on" if v else "off"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        if not math.isfinite(v):
            return ""
        return f"{v:.{digits}g}"
    return str(v)


def _pct(v) -> str:
    return "" if v is None or not math.isfinite(v) else f"{100 * v:.3g} %"


def _esc(s) -> str:
    return html.escape(str(s), quote=True)


def _write_csv(df: pd.DataFrame, path: Path) -> None:
    df.to_csv(path, index=False, float_format=FLOAT_FORMAT, lineterminator="\n")


def _html_table(df: pd.DataFrame, columns: dict, formats: dict | None = None) -> str:
    """``columns``: column -> header; ``formats``: column -> callable."""
    formats = formats or {}
    head = "".join(f"<th>{_esc(h)}</th>" for h in columns.values())
    body = []
    for row in df.to_dict("records"):
        cells = []
        for c in columns:
            v = row.get(c)
            text = formats[c](v) if c in formats else _fmt(v)
            cls = ' class="num"' if isinstance(v, (int, float, np.number)) and not isinstance(v, bool) else ""
            cells.append(f"<td{cls}>{_esc(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return ("<div class=\"tablewrap\"><table><thead><tr>" + head + "</tr></thead><tbody>\n"
            + "\n".join(body) + "\n</tbody></table></div>")


def _setting_label(run: RunData, keys) -> str:
    """Short description of a run's numerical setting over ``keys``."""
    num = run.scene.data["numerics"]
    parts = []
    for k in keys:
        v = num.get(k)
        if k in ("muscl", "renormalization", "shifting"):
            parts.append(f"{'MUSCL' if k == 'muscl' else 'renorm.' if k == 'renormalization' else k} "
                         f"{'on' if v else 'off'}")
        elif k == "integrator":
            parts.append(str(v))
        else:
            parts.append(f"{k} {_fmt(v)}")
    return ", ".join(parts)


def _varying_numerics(runs) -> list:
    keys = []
    for k in _NUMERICS:
        if len({repr(r.scene.data["numerics"].get(k)) for r in runs}) > 1:
            keys.append(k)
    return keys


# --------------------------------------------------------------------------
# figures


class _Figures:
    """Saves figures and tables of one sweep into its sub-directory."""

    def __init__(self, root: Path, label: str):
        self.root = root
        self.label = label
        self.dir = root / label
        self.dir.mkdir(parents=True, exist_ok=True)
        self.files = []

    def figure(self, width=8.0, height=4.0, **kw):
        from matplotlib.figure import Figure
        return Figure(figsize=(width, height), dpi=DPI, layout="constrained", **kw)

    def save_fig(self, fig, name: str, alt: str, caption: str) -> str:
        fname = f"{name}.png"
        fig.savefig(self.dir / fname, dpi=DPI, metadata={"Software": None})
        rel = f"{self.label}/{fname}"
        self.files.append(rel)
        return (f'<figure><img src="{_esc(rel)}" alt="{_esc(alt)}">'
                f"<figcaption>{caption}</figcaption></figure>")

    def save_csv(self, df: pd.DataFrame, name: str) -> str:
        fname = f"{name}.csv"
        _write_csv(df, self.dir / fname)
        rel = f"{self.label}/{fname}"
        self.files.append(rel)
        return rel


def _slug(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", s).strip("_") or "x"


# --------------------------------------------------------------------------
# gas_column_1d sections


def _full_scale(run: RunData, rho_l_fs: float):
    from .analysis import full_scale
    rho_l = run.scene.data["phases"]["liquid"]["rho0"]
    return full_scale(run.time, run.pressure, run.p0, run.scale, rho_l, rho_l_fs)


def _axis_name(column: str) -> str:
    return column[5:] if column.startswith("axis_") else column


def _variant_key(sweep: Sweep, run: RunData) -> tuple:
    """Identifies a run's variant within its base case: the campaign axis
    values, which Froude-scaled runs copy from their scale-1 run."""
    return (str(run.row["base_case"]),) + tuple(repr(run.row.get(a)) for a in sweep.axes)


def _variant_title(sweep: Sweep, run: RunData) -> str:
    extra = ", ".join(f"{_axis_name(a)} = {_fmt(run.row.get(a))}" for a in sweep.axes)
    return str(run.row["base_case"]) + (f" ({extra})" if extra else "")


def section_froude(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Paper Fig. 4: scale 1, PFS and CFS bottom-pressure traces at full scale."""
    groups = {}
    for r in runs:
        groups.setdefault(_variant_key(sweep, r), []).append(r)
    groups = {k: v for k, v in groups.items() if any(r.law != "none" for r in v)}
    if not groups:
        return ('<p class="note">No Froude-scaled (PFS/CFS) runs in this sweep: '
                'no scale comparison.</p>')
    out = ['<p>Bottom-wall gauge pressure p &minus; p<sub>0</sub> at full scale. The '
           'model-scale runs (1:&lambda;) are Froude-scaled back with '
           '<code>analysis.full_scale</code>: t<sub>fs</sub> = t<sub>ms</sub>&radic;&lambda;, '
           '(p &minus; p<sub>0</sub>)<sub>fs</sub> = (p &minus; p<sub>0</sub>)<sub>ms</sub> '
           '&lambda; &rho;<sub>l,fs</sub>/&rho;<sub>l,ms</sub> (same liquid density at both scales '
           'here, so the ratio is 1). Dashed: semi-analytic piston model (closed tube) of the '
           'scale-1 case; dotted: the piston model of the PFS case, scaled the same way.</p>']
    rows = []
    colors = {"none": "C0", "pfs": "C1", "cfs": "C2"}
    styles = {"none": "-", "pfs": "-", "cfs": "--"}
    for key in sorted(groups, key=lambda k: _first_pos(groups[k])):
        grp = sorted(groups[key], key=lambda r: (LAW_ORDER.get(r.law, 9), r.name))
        base = next((r for r in grp if r.law == "none"), None)
        rho_l_fs = (base or grp[0]).scene.data["phases"]["liquid"]["rho0"]
        fig = figs.figure(8.0, 4.4)
        ax = fig.add_subplot()
        t_max = math.inf
        for r in grp:
            t_fs, gauge = _full_scale(r, rho_l_fs)
            t_max = min(t_max, float(t_fs[-1]))
            lab = (f"{r.name}: {LAW_LABEL.get(r.law, r.law)}"
                   + ("" if r.law == "none" else f" 1:{r.ratio:g} \u2192 full scale")
                   + f", S = {r.row.get('impact_number', math.nan):.3g}")
            ax.plot(t_fs, gauge, styles.get(r.law, "-"), color=colors.get(r.law, "C3"),
                    lw=2.4 if r.law == "none" else 1.2, label=lab)
            # the first peak of the index (analysis.first_peak), brought to full scale
            rho_ms = r.scene.data["phases"]["liquid"]["rho0"]
            peak = float(r.row.get("peak", math.nan)) * r.p0 * r.ratio * rho_l_fs / rho_ms
            rows.append({"base_case": str(r.row["base_case"]), "variant": _variant_title(sweep, r),
                         "case": r.name, "law": r.law, "scale": r.scale, "ratio": r.ratio,
                         "S": r.row.get("impact_number"), "peak_fs_Pa": peak,
                         "t_peak_fs_s": float(r.row.get("t_peak", math.nan)) * math.sqrt(r.ratio),
                         "_pos": (_first_pos(grp), LAW_ORDER.get(r.law, 9), _first_pos([r]))})
        tt = np.linspace(0.0, t_max, 1500)
        for r, ls, lab in ((base, "--", "semi-analytic, scale 1"),
                           (next((x for x in grp if x.law == "pfs"), None), ":",
                            "semi-analytic, PFS \u2192 full scale")):
            if r is None or r.ref is None:
                continue
            t_fs = tt
            t_ms = t_fs / math.sqrt(r.ratio)
            from .theory import to_full_scale_pressure
            gauge = to_full_scale_pressure(r.ref.pressure(t_ms) - r.ref.p0, r.ratio, rho_l_fs,
                                           r.scene.data["phases"]["liquid"]["rho0"])
            ax.plot(t_fs, gauge, ls, color="k" if ls == "--" else "0.45", lw=1.0, label=lab)
        ax.set_xlim(0.0, t_max)
        ax.set_xlabel(r"full-scale time $t_{fs} = t_{ms}\sqrt{\lambda}$  [s]")
        ax.set_ylabel(r"full-scale gauge pressure $p - p_0$  [Pa]")
        ax.set_title(f"{_variant_title(sweep, grp[0])}: bottom pressure at full scale "
                     f"(Froude scaling, \u03bb = {grp[-1].ratio:g})", fontsize=10)
        ax.grid(True, alpha=0.3)
        fig.legend(fontsize=7.5, loc="outside lower center", ncol=3)
        out.append(figs.save_fig(
            fig, f"froude_{_slug('_'.join(key))}",
            f"{_variant_title(sweep, grp[0])} bottom gauge pressure at full scale",
            f"{_esc(_variant_title(sweep, grp[0]))}: bottom gauge pressure (Pa) against "
            "full-scale time (s); scale 1 and the 1:&lambda; cases Froude-scaled to full scale."))
    table = pd.DataFrame(rows).sort_values(["_pos"], kind="mergesort")
    base_peak = {}
    for r in table.to_dict("records"):
        if r["law"] == "none":
            base_peak[r["variant"]] = r["peak_fs_Pa"]
    table["peak_over_scale1"] = [r["peak_fs_Pa"] / base_peak[r["variant"]]
                                 if r["variant"] in base_peak else math.nan
                                 for r in table.to_dict("records")]
    table = table.drop(columns="_pos")
    rel = figs.save_csv(table, "froude_peaks")
    out.append("<p>First gauge peak at full scale (the index's first peak, "
               "p<sub>0</sub>(p<sub>max</sub> &minus; p<sub>0</sub>)/p<sub>0</sub>, times "
               "&lambda; &rho;<sub>l,fs</sub>/&rho;<sub>l,ms</sub>; its time times &radic;&lambda;) "
               f'and its ratio to the scale-1 peak (<a href="{_esc(rel)}">froude_peaks.csv</a>):</p>')
    out.append(_html_table(table, {"case": "case", "law": "law", "ratio": "\u03bb", "S": "S",
                                   "peak_fs_Pa": "peak p\u2212p\u2080 full scale [Pa]",
                                   "t_peak_fs_s": "time of peak, full scale [s]",
                                   "peak_over_scale1": "peak / scale-1 peak"},
                           {"ratio": lambda v: _fmt(v), "S": lambda v: _fmt(v, 3)}))
    return "\n".join(out)


def _first_pos(runs) -> int:
    return min(int(r.row.get("_pos", 0)) for r in runs)


def _piston_peak(S, gamma, r):
    from .theory import piston_first_peak
    try:
        return piston_first_peak(S, gamma, r)[1] - 1.0
    except (RuntimeError, ValueError):
        return math.nan


def section_impact(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Paper Fig. 5: first gauge peak (p - p0)/p0 against the impact number S."""
    pts = [r for r in runs if np.isfinite(float(r.row.get("peak", math.nan)))
           and np.isfinite(float(r.row.get("impact_number", math.nan)))]
    if not pts:
        return '<p class="note">No run with a first peak and an impact number.</p>'
    S_all = np.array([float(r.row["impact_number"]) for r in pts])
    lo, hi = S_all.min() / 3.0, S_all.max() * 3.0
    grid = np.geomspace(lo, hi, 70)
    fig = figs.figure(8.0, 5.0)
    ax = fig.add_subplot()
    curves = {}
    for r in pts:
        g = r.scene.data["geometry"]
        gamma = float(r.scene.data["phases"]["gas"]["gamma"])
        curves.setdefault(("closed", round(g["gas_above"] / g["gas_below"], 9), gamma), None)
        curves.setdefault(("open", None, gamma), None)
    for k, (top, rr, gamma) in enumerate(sorted(curves, key=lambda c: (c[0], c[1] or 0, c[2]))):
        y = [_piston_peak(s, gamma, rr if top == "closed" else None) for s in grid]
        lab = (f"semi-analytic, closed tube r = {rr:g}, \u03b3 = {gamma:g}" if top == "closed"
               else f"semi-analytic, open top, \u03b3 = {gamma:g}")
        ax.plot(grid, y, "-" if top == "closed" else "--", color="k" if top == "closed" else "0.5",
                lw=1.0, label=lab, zorder=1)
    markers = {"none": "o", "pfs": "s", "cfs": "^"}
    bases = []
    for r in pts:
        if r.row["base_case"] not in bases:
            bases.append(r.row["base_case"])
    for r in pts:
        c = f"C{bases.index(r.row['base_case']) % 10}"
        ax.plot([float(r.row["impact_number"])], [float(r.row["peak"])], markers.get(r.law, "D"),
                color=c, ms=7, mfc="none" if r.law == "cfs" else c, mew=1.5, zorder=3)
    # legend: colour = base case, marker = scale / law
    for k, b in enumerate(bases):
        ax.plot([], [], "o", color=f"C{k % 10}", ms=7, label=f"SPH {b}")
    for law in [lw for lw in LAW_ORDER if any(r.law == lw for r in pts)]:
        ax.plot([], [], markers[law], color="0.3", ms=7, mfc="none" if law == "cfs" else "0.3",
                mew=1.5, label=LAW_LABEL[law] + ("" if law == "none" else " 1:\u03bb"))
    by_variant = {}
    for r in pts:
        by_variant.setdefault(_variant_key(sweep, r), {})[r.law] = r
    n_arrows = 0
    for d in by_variant.values():
        if "none" in d and "pfs" in d:
            a, b = d["none"], d["pfs"]
            c = f"C{bases.index(a.row['base_case']) % 10}"
            ax.annotate("", xy=(float(b.row["impact_number"]), float(b.row["peak"])),
                        xytext=(float(a.row["impact_number"]), float(a.row["peak"])),
                        arrowprops=dict(arrowstyle="-|>", color=c, lw=1.0, mutation_scale=12,
                                        shrinkA=6, shrinkB=6, connectionstyle="arc3,rad=-0.15"),
                        zorder=2)
            n_arrows += 1
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo, hi)
    ax.set_xlabel(r"impact number $S = \rho_l\, g\, h\, /\, p_0$" + "  [\u2013]")
    ax.set_ylabel(r"first peak $(p_{max} - p_0)\, /\, p_0$" + "  [\u2013]")
    ax.set_title("First bottom-pressure peak against the impact number"
                 + (" (arrows: scale 1 \u2192 PFS 1:\u03bb)" if n_arrows else ""), fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    return ("<p>SPH first peak of every run (o scale 1, &#9632; PFS, &#9651; CFS) against S, "
            "and the piston model's first peak: closed tube with the run's "
            "r = gas_above/gas_below and open top. Partial Froude scaling divides S by "
            "&lambda; (arrows), complete scaling keeps it.</p>"
            + figs.save_fig(fig, "impact_number", "first peak against impact number",
                            "First gauge peak (p<sub>max</sub> &minus; p<sub>0</sub>)/p<sub>0</sub> "
                            "against the impact number S (log-log), SPH and semi-analytic."))


def _convergence_groups(runs):
    groups = {}
    for r in runs:
        key = (str(r.row["base_case"]), r.law, r.physics(), r.numerics())
        groups.setdefault(key, []).append(r)
    out = []
    for key, grp in groups.items():
        if len({r.dx for r in grp}) >= 2:
            out.append(sorted(grp, key=lambda r: -r.dx))
    return sorted(out, key=_first_pos)


def _merge_identical(groups):
    """Groups of runs whose first peaks agree to 7 digits at every dx (e.g. two
    time integrators when the time-stepping error is negligible) are shown
    once: returns a list of lists of groups."""
    merged = {}
    for grp in groups:
        r0 = grp[0]
        sig = (str(r0.row["base_case"]), r0.law, r0.physics(),
               tuple((r.dx, f"{float(r.row.get('peak', math.nan)):.7g}") for r in grp))
        merged.setdefault(sig, []).append(grp)
    return list(merged.values())


def _multi_setting_label(runs, keys) -> str:
    """Setting label of several runs: values that differ joined with '/'."""
    parts = []
    for k in keys:
        labels = []
        for r in runs:
            lab = _setting_label(r, [k])
            if lab not in labels:
                labels.append(lab)
        parts.append(" = ".join(labels) if len(labels) > 1 else labels[0])
    return ", ".join(parts)


def _case_title(r0) -> str:
    return (f"{r0.row['base_case']} ({LAW_LABEL.get(r0.law, r0.law)}"
            + (f" 1:{r0.ratio:g}" if r0.law != "none" else "") + ")")


def section_convergence(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Paper Fig. 3: traces per dx with a zoom on the first crest; |error| vs dx."""
    groups = _convergence_groups(runs)
    if not groups:
        return None
    vary = _varying_numerics(runs)
    one_case = len({(str(g[0].row["base_case"]), g[0].law) for g in groups}) == 1
    out = ["<p>Runs that differ only by the particle spacing dx. Left: bottom gauge pressure "
           "p &minus; p<sub>0</sub> (Pa) against time (s) at the run's own scale, with the "
           "semi-analytic piston model; right: zoom on the first crest. Error: relative error of "
           "the first peak (p<sub>max</sub> &minus; p<sub>0</sub>)/p<sub>0</sub> against the "
           "piston model. Settings whose first peaks agree to 7 digits at every dx are drawn "
           "once (their labels joined by =).</p>"]
    rows = []
    err_fig = figs.figure(9.0, 4.6)
    eax = err_fig.add_subplot()
    marks = "osD^vP*Xph<>"
    for gi, grp in enumerate(groups):
        r0 = grp[0]
        dxs = np.array([r.dx for r in grp])
        errs = np.array([float(r.row.get("peak_error", math.nan)) for r in grp])
        order = observed_order(dxs, errs)
        for r, e in zip(grp, errs):
            rows.append({"group": gi + 1, "base_case": str(r.row["base_case"]), "law": r.law,
                         "setting": _setting_label(r0, vary) if vary else "", "case": r.name,
                         "dx_m": r.dx, "n_particles": r.row.get("n_particles"),
                         "peak": r.row.get("peak"), "ref_peak": r.row.get("ref_peak"),
                         "peak_error": e, "abs_peak_error": abs(e), "observed_order": order})
    for mi, family in enumerate(_merge_identical(groups)):
        grp = family[0]
        r0 = grp[0]
        setting = _multi_setting_label([g[0] for g in family], vary) if vary else ""
        title = _case_title(r0) + (f", {setting}" if setting else "")
        legend_title = (setting or _case_title(r0)) if one_case else title
        fig = figs.figure(9.0, 3.6)
        ax, zx = fig.subplots(1, 2, width_ratios=[1.6, 1.0])
        ref = r0.ref
        cmap = _cmap(len(grp))
        for k, r in enumerate(grp):
            ax.plot(r.time, r.pressure - r.p0, color=cmap[k], lw=1.1, label=f"dx = {r.dx:g} m")
            zx.plot(r.time, r.pressure - r.p0, color=cmap[k], lw=1.2)
        t_end = min(float(r.time[-1]) for r in grp)
        if ref is not None:
            tt = np.linspace(0.0, t_end, 1500)
            pr = ref.pressure(tt) - ref.p0
            ax.plot(tt, pr, "k--", lw=1.0, label="semi-analytic")
            zx.plot(tt, pr, "k--", lw=1.0)
            tc, half = ref.t_peak, 0.07 * ref.period
        else:
            tc = float(np.median([r.row.get("t_peak", 0.0) for r in grp]))
            half = 0.15 * tc
        lo_t, hi_t = max(0.0, tc - half), min(t_end, tc + half)
        vals = [r.pressure[(r.time >= lo_t) & (r.time <= hi_t)] - r.p0 for r in grp]
        vals = np.concatenate([v for v in vals if v.size] + ([pr[(tt >= lo_t) & (tt <= hi_t)]]
                                                               if ref is not None else []))
        if vals.size:
            vmin, vmax = float(vals.min()), float(vals.max())
            pad = 0.05 * (vmax - vmin or abs(vmax) or 1.0)
            zx.set_ylim(vmin - pad, vmax + pad)
        zx.set_xlim(lo_t, hi_t)
        ax.axvspan(lo_t, hi_t, color="0.9", zorder=0)
        for a in (ax, zx):
            a.grid(True, alpha=0.3)
            a.set_xlabel("time t  [s]" + ("" if r0.scale == 1 else f" (model scale 1:{r0.ratio:g})"))
        ax.set_ylabel(r"bottom gauge pressure $p - p_0$  [Pa]")
        ax.set_xlim(0.0, t_end)
        zx.set_title("first crest (zoom)", fontsize=9)
        fig.suptitle(f"Convergence: {title}", fontsize=10)
        ax.legend(fontsize=7.5, loc="best")
        out.append(figs.save_fig(fig, f"convergence_{mi + 1}", f"convergence traces {title}",
                                 f"{_esc(title)}: bottom gauge pressure (Pa) against time (s) "
                                 "per particle spacing, zoom on the first crest."))
        dxs = np.array([r.dx for r in grp])
        errs = np.array([float(r.row.get("peak_error", math.nan)) for r in grp])
        order = observed_order(dxs, errs)
        ok = np.isfinite(errs) & (errs != 0)
        if np.any(ok):
            eax.loglog(dxs[ok], np.abs(errs[ok]), "-", marker=marks[mi % len(marks)],
                       color=f"C{mi % 10}", ms=6, lw=1.3,
                       label=(f"{legend_title}: order {order:.2f}" if math.isfinite(order)
                              else legend_title))
    eax.set_xlabel("particle spacing dx  [m]")
    eax.set_ylabel("|first-peak error| vs semi-analytic  [\u2013]")
    eax.set_title("First-peak error against resolution (slope = observed order)"
                  + (f": {_case_title(groups[0][0])}" if one_case else ""), fontsize=10)
    eax.grid(True, which="both", alpha=0.25)
    err_fig.legend(fontsize=7.5, loc="outside right upper")
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "convergence")
    orders = table.drop_duplicates("group")
    out.append(figs.save_fig(err_fig, "convergence_error", "peak error against dx",
                             "|relative first-peak error| against dx (log-log), "
                             "least-squares slope = observed order."))
    out.append(f'<p>Observed order of the first-peak error (least-squares slope of '
               f'log|error| on log dx; <a href="{_esc(rel)}">convergence.csv</a>). An order '
               "near zero or negative means the error does not shrink with dx over this range "
               "(a small error at a coarse dx is then a cancellation, not convergence):</p>")
    out.append(_html_table(orders, {"base_case": "case", "law": "law", "setting": "setting",
                                    "observed_order": "observed order"},
                           {"observed_order": lambda v: _fmt(v, 3)}))
    return "\n".join(out)


def _cmap(n):
    from matplotlib import colormaps
    cm = colormaps["viridis"]
    return [cm(0.85 * k / max(n - 1, 1)) for k in range(n)]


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
        title = (f"{r0.row['base_case']} ({LAW_LABEL.get(r0.law, r0.law)}"
                 + (f" 1:{r0.ratio:g}" if r0.law != "none" else "") + ")")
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
        settings = []
        for s in tab["setting"]:
            if s not in settings:
                settings.append(s)
        marks = "osD^vP*Xph<>"
        for s_i, s in enumerate(settings):
            sub = tab[tab["setting"] == s]
            ax.scatter(sub["wall_time_s"], sub["abs_peak_error"], s=42,
                       c=[cmap[d] for d in sub["dx_m"]], marker=marks[s_i % len(marks)],
                       edgecolors="k", linewidths=0.5, zorder=3)
            ax.scatter([], [], s=42, color="0.75", marker=marks[s_i % len(marks)],
                       edgecolors="k", linewidths=0.5, label=s or "SPH runs (colour: dx)")
        fr = tab[tab["pareto"]].sort_values(["wall_time_s", "abs_peak_error"], kind="mergesort")
        if not fr.empty:
            ax.step(fr["wall_time_s"], fr["abs_peak_error"], where="post", color="C3", lw=1.3,
                    label="Pareto front", zorder=2)
            ax.scatter(fr["wall_time_s"], fr["abs_peak_error"], s=130, facecolors="none",
                       edgecolors="C3", linewidths=1.3, zorder=4)
        for tol in TOLERANCES:
            ax.axhline(tol, color="0.4", ls=":", lw=0.9)
            ax.annotate(f"{100 * tol:g} %", xy=(1.0, tol), xycoords=("axes fraction", "data"),
                        xytext=(-4, 2), textcoords="offset points", ha="right", fontsize=8,
                        color="0.3")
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
# falling_patch_2d sections (PHYSICS.md §5, paper Table 2 and Figs 7-10)
#
# Every quantity is shown at full scale: model-scale (1:lambda) runs are
# Froude-scaled back (PHYSICS.md §3): times and velocities x sqrt(lambda),
# lengths x lambda, gauge pressures x lambda rho_l,fs/rho_l,ms.

#: Filling ratio below which a void cavity is flagged (Section "Filling ratio").
FILLING_THRESHOLD = 0.8
#: Full-scale time of the paper's interface-velocity check (Fig. 7), s.
PATCH_T_CHECK = 0.4
#: Relative change of the peak between the two finest dx above which the
#: convergence section says "not converged".
PATCH_CONVERGED = 0.05
_GAS_COLOUR, _LIQUID_COLOUR = "#9ecae1", "#08519c"


def _ordered_patch_runs(sweep: Sweep, runs: list) -> list:
    """Runs by variant group (first appearance), then scale 1 / PFS / CFS, then index order."""
    first = {}
    for r in sorted(runs, key=lambda r: int(r.row.get("_pos", 0))):
        first.setdefault(_variant_key(sweep, r), len(first))
    return sorted(runs, key=lambda r: (first[_variant_key(sweep, r)], LAW_ORDER.get(r.law, 9),
                                       int(r.row.get("_pos", 0))))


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
    analysis.patch_metrics), rise time, pulse width, the dominant frequency
    after the first pulse; the centre-line interface velocity and height; the
    filling ratio; the phase masses; free-fall touch-down."""
    if "patch" in run.cache:
        return run.cache["patch"]
    from .analysis import dominant_frequency, free_fall, pulse_width, rise_time
    from .store import read_run
    lam = run.ratio
    sq = math.sqrt(lam)
    t_fs, gauge = _full_scale(run, _rho_l_fs(sweep, runs, run))
    k = int(np.argmax(gauge))
    peak, t_peak = float(gauge[k]), float(t_fs[k])
    width = pulse_width(t_fs, gauge, 0.0)
    d = {"t": t_fs, "gauge": gauge, "peak": peak, "t_peak": t_peak,
         "rise": rise_time(t_fs, gauge, 0.0), "width": width,
         # PFS1's gas-pocket oscillation (PHYSICS.md §5) shows as a dominant
         # frequency of the trace after the first pulse
         "freq": dominant_frequency(t_fs, gauge, t_from=t_peak + width)}
    t_ff, v_ff = free_fall(run.scene)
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
        d["mass"] = np.asarray(ds["phase_mass"].values, dtype=float)
        d["phase_names"] = [str(n) for n in ds["phase_name"].values]
        d["snapshot_time"] = np.asarray(ds["snapshot_time"].values, dtype=float) * sq
    finally:
        ds.close()
    run.cache["patch"] = d
    return d


def _patch_snapshot(sweep: Sweep, run: RunData, k: int) -> dict:
    """Particle positions, phase names and pressures of snapshot ``k`` (model scale)."""
    from .store import read_run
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


def section_patch_pressure(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Paper Figs 8-9 (PHYSICS.md §5): bottom-centre gauge pressure at full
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


def section_patch_velocity(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Paper Fig. 7 (PHYSICS.md §5): vertical velocity of the liquid's lower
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
        # analysis.patch_metrics values (run's own scale, at 0.4/sqrt(lambda) s) -> full scale;
        # empty when the run ends before (patch_metrics would clamp to the last sample)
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
               "<code>analysis.patch_metrics</code>, times &radic;&lambda;) and its relative "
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
    # R1 (light gas) against R2 (heavy gas), PHYSICS.md §5: the heavy gas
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


def section_patch_particles(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Paper Fig. 10 (PHYSICS.md §5): particles of the scale-1 runs at the
    snapshot nearest the pressure peak and at the last one, full tank."""
    sel = [r for r in _ordered_patch_runs(sweep, runs) if r.law == "none"]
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


def section_patch_filling(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """Void cavities and conservation (PHYSICS.md §5; the paper's SPH-flow failure
    mode in the breaking-wave case): minimum filling ratio against full-scale
    time, phase-mass error, gas inside the liquid and trapped under it."""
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
        m = d["mass"]
        err = np.max(np.abs(m / m[:, :1] - 1.0), axis=1)
        for name, e in zip(d["phase_names"], err):
            rec[f"mass_error_{name}"] = float(e)
        rec["mass_error"] = float(np.max(err))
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
                                   "mass_error": "phase-mass error",
                                   "gas_in_liquid_end": "gas in liquid (end)",
                                   "gas_under_liquid_end": "gas under liquid (end)",
                                   "interface_height_end_fs_m": "interface height (end) [m]"},
                           {"law": lambda v: LAW_LABEL.get(str(v), str(v)),
                            "mass_error": lambda v: _fmt(v, 2),
                            "filling_min": lambda v: _fmt(v, 3)}))
    return "\n".join(out)


def section_patch_convergence(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    """PHYSICS.md §5: 'at dx = 0.1 m the peak is not converged (paper: 10 ->
    2.5 cm still moving); convergence must be shown, not assumed' — the
    bottom-centre peak and its time against dx for runs that differ only by dx."""
    groups = _convergence_groups(runs)
    if not groups:
        return None
    out = ["<p>Runs that differ only by the particle spacing dx (full-scale dx = "
           "dx<sub>ms</sub>&lambda; for model-scale runs). Left: bottom-centre gauge pressure "
           "around the impact at full scale; middle and right: the maximum gauge pressure and "
           "its time against dx. No reference value exists: the change between successive "
           "resolutions is what the sweep shows.</p>"]
    rows = []
    notes = []
    for gi, grp in enumerate(groups):
        r0 = grp[0]
        data = [_patch(sweep, runs, r) for r in grp]
        finest = data[-1]
        fig = figs.figure(10.0, 3.6)
        tx, px, qx = fig.subplots(1, 3, width_ratios=[1.5, 1.0, 1.0])
        cmap = _cmap(len(grp))
        t_ff = data[0]["t_ff"]
        t_max = min(float(d["t"][-1]) for d in data)
        for k, (r, d) in enumerate(zip(grp, data)):
            tx.plot(d["t"], d["gauge"], color=cmap[k], lw=1.1, label=f"dx = {r.dx * r.ratio:g} m")
        lo, hi = (max(0.0, t_ff - 0.1), min(t_max, t_ff + 0.15)) if t_max > t_ff - 0.1 \
            else (0.0, t_max)
        tx.set_xlim(lo, hi)
        if t_ff <= t_max:
            tx.axvline(t_ff, color="k", ls=":", lw=0.9)
        tx.set_xlabel("full-scale time [s]")
        tx.set_ylabel(r"gauge pressure $p - p_0$  [Pa]")
        tx.legend(fontsize=7)
        dx_fs = np.array([r.dx * r.ratio for r in grp])
        peaks = np.array([d["peak"] for d in data])
        tpk = np.array([d["t_peak"] for d in data])
        px.plot(dx_fs, peaks, "o-", color="C0")
        qx.plot(dx_fs, tpk, "s-", color="C1")
        if t_ff <= t_max:
            qx.axhline(t_ff, color="k", ls=":", lw=0.9, label="free-fall touch-down")
            qx.legend(fontsize=7)
        px.set_ylabel("peak gauge pressure [Pa]")
        qx.set_ylabel("time of peak [s]")
        for a in (px, qx):
            a.set_xscale("log")
            a.set_xticks(dx_fs, [f"{v:g}" for v in dx_fs])
            a.minorticks_off()
            a.set_xlabel("full-scale dx  [m]")
            a.invert_xaxis()
        for a in (tx, px, qx):
            a.grid(True, which="both", alpha=0.3)
        title = _case_title(r0)
        fig.suptitle(f"Convergence of the bottom-centre peak: {title}", fontsize=10)
        for k, (r, d) in enumerate(zip(grp, data)):
            rows.append({"group": gi + 1, "base_case": str(r.row["base_case"]), "law": r.law,
                         "case": r.name, "dx_m": r.dx, "dx_fs_m": dx_fs[k],
                         "n_particles": r.row.get("n_particles"), "peak_fs_Pa": d["peak"],
                         "t_peak_fs_s": d["t_peak"], "rise_time_fs_s": d["rise"],
                         "pulse_width_fs_s": d["width"],
                         "peak_change_vs_coarser": (d["peak"] / data[k - 1]["peak"] - 1.0
                                                    if k else math.nan),
                         "peak_vs_finest": d["peak"] / finest["peak"] - 1.0,
                         "t_end_fs_s": float(d["t"][-1])})
        out.append(figs.save_fig(fig, f"patch_convergence_{gi + 1}",
                                 f"convergence of the peak {title}",
                                 f"{_esc(title)}: bottom-centre gauge pressure (Pa) per dx around "
                                 "the impact, its maximum and the time of the maximum against "
                                 "the full-scale dx (m, finer to the right)."))
        change = peaks[-1] / peaks[-2] - 1.0
        verdict = ("within" if abs(change) <= PATCH_CONVERGED else "<b>not</b> within")
        notes.append(f"<li>{_esc(title)}: from dx = {dx_fs[-2]:g} m to {dx_fs[-1]:g} m the peak "
                     f"changes by {_pct(change)} ({verdict} {100 * PATCH_CONVERGED:g} %), "
                     f"its time by {tpk[-1] - tpk[-2]:+.3g} s.</li>")
    table = pd.DataFrame(rows)
    rel = figs.save_csv(table, "patch_convergence")
    out.append("<ul>" + "".join(notes) + "</ul>")
    out.append(f'<p>Peak against dx (<a href="{_esc(rel)}">patch_convergence.csv</a>):</p>')
    out.append(_html_table(table, {"case": "case", "law": "law", "dx_fs_m": "dx full scale [m]",
                                   "n_particles": "particles",
                                   "peak_fs_Pa": "peak p\u2212p\u2080 [Pa]",
                                   "t_peak_fs_s": "t peak [s]",
                                   "pulse_width_fs_s": "pulse width [s]",
                                   "peak_change_vs_coarser": "change vs coarser dx",
                                   "peak_vs_finest": "vs finest dx"},
                           {"law": lambda v: LAW_LABEL.get(str(v), str(v)),
                            "peak_fs_Pa": _pa,
                            "peak_change_vs_coarser": _pct, "peak_vs_finest": _pct}))
    return "\n".join(out)


#: Report sections per scene kind: (title, function(sweep, runs, figs) -> html | None).
#: A new kind (e.g. a 2D falling patch) adds its entry here.
KIND_SECTIONS = {
    "gas_column_1d": (
        ("Froude scaling: full-scale traces (paper Fig. 4)", section_froude),
        ("First peak against the impact number (paper Fig. 5)", section_impact),
        ("Convergence (paper Fig. 3)", section_convergence),
        ("Cost of accuracy", section_cost),
    ),
    # 2D falling liquid patch, PHYSICS.md §5 (paper Table 2, Figs 7-10)
    "falling_patch_2d": (
        ("Bottom pressure at full scale (paper Figs 8-9)", section_patch_pressure),
        ("Interface velocity on the centre line (paper Fig. 7)", section_patch_velocity),
        ("Particles (paper Fig. 10)", section_patch_particles),
        ("Filling ratio and conservation", section_patch_filling),
        ("Convergence of the bottom-centre peak (PHYSICS.md \u00a75)", section_patch_convergence),
    ),
}


# --------------------------------------------------------------------------
# cases table




def cases_table(sweep: Sweep) -> pd.DataFrame:
    """One row per run of the index (ordered: base case, scale 1 / PFS / CFS,
    campaign order), with the quantities of the index and the full-scale peak."""
    idx = sweep.index.copy()
    idx["_pos"] = np.arange(len(idx))
    first = {}
    for b in idx["base_case"].astype(str):
        first.setdefault(b, len(first))
    idx["_base"] = idx["base_case"].astype(str).map(first)
    idx["_law"] = idx["law"].astype(str).map(lambda s: LAW_ORDER.get(s, 9))
    idx = idx.sort_values(["_base", "_law", "_pos"], kind="mergesort")
    rows = []
    for row in idx.to_dict("records"):
        run = sweep.run_of(str(row["case"]))
        g = lambda k: row.get(k, math.nan)  # noqa: E731
        rec = {"sweep": sweep.label, "case": row["case"], "base_case": row["base_case"],
               "law": row["law"], "scale": g("scale"),
               "kind": run.kind if run else "",
               "dx_m": run.dx if run else g("dx")}
        for a in sweep.axes:
            rec[a] = row.get(a)
        peak, ref_peak = float(g("peak")), float(g("ref_peak"))
        err = float(g("peak_error"))
        rec.update({
            "S": g("impact_number"), "p0_Pa": g("p0"), "rho_liquid": g("rho_liquid"),
            "peak": peak, "t_peak_s": g("t_peak"), "ref_peak": ref_peak,
            "ref_t_peak_s": g("ref_t_peak"), "peak_error": err, "abs_peak_error": abs(err),
            "t_peak_error": g("t_peak_error"),
        })
        scale = float(g("scale"))
        ratio = 1.0 / scale if scale > 0 else math.nan
        rec["peak_fs_Pa"] = peak * float(g("p0")) * ratio
        rec["t_peak_fs_s"] = float(g("t_peak")) * math.sqrt(ratio)
        rec.update({"wall_time_s": g("wall_time_s"), "compile_time_s": g("compile_time_s"),
                    "n_steps": g("n_steps"), "n_particles": g("n_particles"),
                    "n_pairs": g("n_pairs"), "particle_steps_per_s": g("particle_steps_per_s"),
                    "status": row["status"], "run_id": row["run_id"]})
        rows.append(rec)
    df = pd.DataFrame(rows)
    for c in ("n_steps", "n_particles", "n_pairs"):
        if c in df and df[c].notna().all():
            df[c] = df[c].astype("int64")
    return df


def _cases_html(df: pd.DataFrame, axes) -> str:
    cols = {"case": "case", "law": "law", "scale": "scale", "dx_m": "dx [m]"}
    cols.update({a: _axis_name(a) for a in axes if _axis_name(a) != "dx"})
    cols.update({"S": "S", "peak": "peak (p\u2212p\u2080)/p\u2080", "t_peak_s": "t peak [s]",
                 "ref_peak": "semi-analytic peak", "peak_error": "peak error",
                 "wall_time_s": "wall [s]", "n_steps": "steps", "n_particles": "particles",
                 "status": "status"})
    return _html_table(df, cols, {"law": lambda v: LAW_LABEL.get(str(v), str(v)),
                                  "peak_error": _pct, "S": lambda v: _fmt(v, 3),
                                  "wall_time_s": lambda v: _fmt(v, 3),
                                  "scale": lambda v: _fmt(v, 4)})


# --------------------------------------------------------------------------
# page


_CSS = """
body { font-family: sans-serif; max-width: 1100px; margin: 1.5em auto; padding: 0 1em;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { border-bottom: 2px solid #ccc; margin-top: 2em; }
h3 { margin-top: 1.6em; }
figure { margin: 1em 0; } figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; }
.tablewrap { overflow-x: auto; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 2px 6px; } th { background: #f0f0f0; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.note { background: #fff8e0; border-left: 4px solid #e0b000; padding: 0.3em 0.8em; }
code { background: #f4f4f4; padding: 0 2px; }
"""


def _sweep_html(sweep: Sweep, figs: _Figures) -> str:
    out = [f'<section id="{_esc(sweep.label)}">',
           f"<h2>Sweep {_esc(sweep.label)}</h2>",
           f"<p>Sweep directory <code>{_esc(sweep.path)}</code>: {len(sweep.index)} runs in "
           f"index.csv, {len(sweep.runs)} complete"
           + (f", {len(sweep.failed)} failed" if sweep.failed else "")
           + (f", {len(sweep.pending)} not computed" if sweep.pending else "")
           + (f"; campaign axes: {_esc(', '.join(map(_axis_name, sweep.axes)))}"
              if sweep.axes else "")
           + ".</p>"]
    if sweep.failed:
        out.append(f'<p class="note">Failed runs (in the table, not in the figures): '
                   f"{_esc(', '.join(sweep.failed))}.</p>")
    if sweep.pending:
        out.append(f'<p class="note">Runs not computed yet (rerun the sweep): '
                   f"{_esc(', '.join(sweep.pending))}.</p>")
    kinds = []
    for r in sweep.runs:
        if r.kind not in kinds:
            kinds.append(r.kind)
    for kind in kinds:
        runs = [r for r in sweep.runs if r.kind == kind]
        sections = KIND_SECTIONS.get(kind)
        if sections is None:
            out.append(f'<p class="note">{len(runs)} run(s) of scene kind <code>{_esc(kind)}'
                       "</code>: no report section for this kind yet; they appear in the cases "
                       "table only.</p>")
            continue
        for title, fn in sections:
            body = fn(sweep, runs, figs)
            if body:
                out.append(f"<h3>{_esc(title)}" + (f" &mdash; {_esc(kind)}" if len(kinds) > 1
                                                    else "") + "</h3>")
                out.append(body)
    table = cases_table(sweep)
    rel = figs.save_csv(table, "cases")
    out.append("<h3>Cases</h3>")
    out.append("<p>Every run of the index: impact number S, first gauge peak "
               "(p<sub>max</sub> &minus; p<sub>0</sub>)/p<sub>0</sub> and its time (run's own "
               "scale), semi-analytic peak, relative error peak/semi-analytic &minus; 1, wall "
               "time (compile excluded), steps, particles. All columns, including full-scale "
               f'peaks and compile times: <a href="{_esc(rel)}">cases.csv</a>.</p>')
    out.append(_cases_html(table, sweep.axes))
    out.append("</section>")
    return "\n".join(out)


def _page(sweeps, body: list) -> str:
    from . import __version__
    toc = "".join(f'<li><a href="#{_esc(s.label)}">{_esc(s.label)}</a></li>' for s in sweeps)
    names = ", ".join(s.label for s in sweeps)
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>sphimpact report: {_esc(names)}</title>\n"
            f"<style>{_CSS}</style>\n</head>\n<body>\n"
            f"<h1>sphimpact report: {_esc(names)}</h1>\n"
            "<p>Two-phase SPH liquid-impact runs against the semi-analytic piston model "
            "(Guilcher et al., ISOPE 2010; PHYSICS.md &sect;3&ndash;5). Pressures are at the "
            "bottom wall probe; p<sub>0</sub> is the initial (ullage) pressure; S = "
            "&rho;<sub>l</sub> g h/p<sub>0</sub>; PFS/CFS: partial/complete Froude scaling at "
            f"1:&lambda;. Built by sphimpact {_esc(__version__)}.</p>\n"
            f"<nav><ul>{toc}</ul></nav>\n" + "\n".join(body) + "\n</body>\n</html>\n")


def build_report(dirs, out=None, progress=None) -> Path:
    """Build the report of the sweep directories ``dirs`` into ``out``
    (default :func:`default_out`); returns the path of index.html."""
    import matplotlib
    if not dirs:
        raise InputError("DIR", "give at least one sweep directory")
    paths = [check_sweep_dir(d) for d in dirs]       # every input checked first
    out = Path(out) if out is not None else default_out(dirs)
    _check_out(out, dirs)
    used = set()
    sweeps = []
    for p in paths:
        # one sweep: named after the report (reports/table1 -> "table1")
        sw = load_sweep(p, _label(out if len(paths) == 1 else p, used))
        sw.index = sw.index.copy()
        for k, r in enumerate(sw.index.to_dict("records")):
            run = sw.run_of(str(r["case"]))
            if run is not None:
                run.row["_pos"] = k
        sweeps.append(sw)
        if progress:
            progress(f"read {p}: {len(sw.runs)} runs")

    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / f".{out.name}.tmp-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    try:
        body = []
        style = {"font.size": 9, "axes.titlesize": 10, "svg.hashsalt": "sphimpact",
                 "path.simplify": True}
        with matplotlib.rc_context(style):
            for sw in sweeps:
                figs = _Figures(tmp, sw.label)
                body.append(_sweep_html(sw, figs))
                if progress:
                    progress(f"{sw.label}: {len(figs.files)} files")
        (tmp / "index.html").write_text(_page(sweeps, body), encoding="utf-8")
        old = None
        if out.exists():
            old = out.parent / f".{out.name}.old-{os.getpid()}"
            os.replace(out, old)
        os.replace(tmp, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out / "index.html"
