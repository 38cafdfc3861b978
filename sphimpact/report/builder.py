"""`sphimpact report`: an HTML page of figures and tables from sweep directories.

    sphimpact report DIR [DIR ...] [--out reports/NAME]

Each DIR is a sweep directory (``runs/<run_id>.nc`` + ``index.csv``, see
:mod:`sphimpact.workflow.sweep`). The report directory holds ``index.html`` (no
scripts, no external resources, every link relative), and per sweep a
sub-directory of PNG figures and CSV tables; no netCDF is copied.

Per sweep the page has, for the runs of each scene kind, the sections its
case names (:attr:`sphimpact.cases.base.Case.report_sections`: title and
"module:function", the function imported here and called with the sweep,
the kind's runs and the figure writer); runs of a kind without sections are
listed in the cases table and named in a note. The sections are modules of
this package, one per study; what they share is :mod:`sphimpact.report.common`.

Every kind gets the cases table (``cases.csv``): S, first peak, its time, the
semi-analytic peak and the relative error (as in index.csv, computed by
:func:`sphimpact.workflow.analysis.summary`), wall time, steps, particles.

Determinism: the CSV tables (and the page) depend only on the sweep
directories: rows in a fixed order, floats in a fixed format, no dates. PNGs
are saved without the Software/date metadata.

The report is built in a temporary directory next to ``--out`` and renamed
over it at the end (an older report there is replaced; a directory that is
not a report is refused).
"""
from __future__ import annotations

import importlib
import math
import os
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from sphimpact.cases import get_case
from sphimpact.errors import InputError
from sphimpact.report.common import (LAW_LABEL, LAW_ORDER, NUMERICS, _axis_name, _esc, _Figures,
                                     _fmt, _html_table, _pct)

__all__ = ["build_report", "check_sweep_dir", "default_out", "cases_table"]

_REQUIRED_COLUMNS = ("case", "base_case", "law", "run_id", "file", "status")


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
    ref: object = None        # the case's reference (Case.reference) or None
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
        items = [(k, num.get(k)) for k in NUMERICS if k not in exclude]
        items.append(("effects", str(self.row.get("effects", ""))))
        # the per-phase scheme choices (out of physics(), so here: two runs that
        # differ only by one are not one convergence series)
        for name, ph in sorted(self.scene.data.get("phases", {}).items()):
            items += [(f"phases.{name}.{k}", repr(ph[k])) for k in self.NUMERICAL_PHASE_KEYS
                      if k in ph]
        return tuple(items)

    #: Phase keys that are numerics, not physics (the mass_ratio_limit effect's,
    #: the wall_muscl effect's per-phase choice, the low_dissipation effect's
    #: limiter).
    NUMERICAL_PHASE_KEYS = ("max_mass_ratio", "wall_muscl", "dissipation_limiter")

    def physics(self) -> tuple:
        """Everything of the scene but numerics, output and the name, with the
        Froude-scaled quantities brought back to full scale where needed."""
        flat = []

        def walk(node, path):
            for k, v in node.items():
                p = path + (k,)
                if isinstance(v, dict):
                    walk(v, p)
                elif (p[0] not in ("numerics", "output", "effects") and p != ("scene", "name")
                      and not (p[0] == "phases" and p[-1] in self.NUMERICAL_PHASE_KEYS)):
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
    """Probe of the report's traces: the one named "bottom", else the first."""
    names = [str(n) for n in ds["probe_name"].values] if "probe_name" in ds else []
    return names.index("bottom") if "bottom" in names else 0


def _load_run(sweep_dir: Path, row: dict) -> RunData:
    from sphimpact.io.store import read_run
    from sphimpact.workflow.analysis import scene_of
    path = sweep_dir / str(row["file"])
    try:
        ds = read_run(path, load=False)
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
    except InputError:
        raise
    except Exception as exc:   # truncated, not netCDF, or not a run file
        reason = " ".join(str(exc).split())[:120]
        raise InputError(str(path), f"is not a readable run file ({type(exc).__name__}: "
                                    f"{reason}); run `sphimpact sweep` on {sweep_dir} again "
                                    "to recompute it") from None
    ref = scene.case.reference(scene)   # None for scenes without a semi-analytic reference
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
    # campaign axes: the axis_<label> columns (the other columns beyond the
    # standard ones are the case's summary metrics)
    axes = [c for c in index.columns if c.startswith("axis_")]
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


def _sections(kind: str) -> list:
    """(title, function) of the report sections of a scene kind: its case's
    report_sections, each "module:function" imported."""
    out = []
    for title, target in get_case(kind).report_sections:
        module, _, name = target.partition(":")
        out.append((title, getattr(importlib.import_module(module), name)))
    return out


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
        sections = _sections(kind)
        if not sections:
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
    from sphimpact import __version__
    toc = "".join(f'<li><a href="#{_esc(s.label)}">{_esc(s.label)}</a></li>' for s in sweeps)
    names = ", ".join(s.label for s in sweeps)
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>sphimpact report: {_esc(names)}</title>\n"
            f"<style>{_CSS}</style>\n</head>\n<body>\n"
            f"<h1>sphimpact report: {_esc(names)}</h1>\n"
            "<p>Two-phase SPH liquid-impact runs (Guilcher et al., ISOPE 2010) against the "
            "references of their scene kinds (docs/METHOD.md &sect;4, &sect;5, &sect;8). Pressures are "
            "absolute unless marked gauge; p<sub>0</sub> is the initial (ullage) pressure; S = "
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
