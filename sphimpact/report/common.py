"""What the report's sections share: the figure and table writer of a sweep
(:class:`_Figures`), HTML tables and number formatting, the variant and
convergence groups of runs, Froude scaling of a run's trace back to full
scale (paper Figs 4 and 8-9), and the pure helpers of the convergence and
cost studies (:func:`pareto_front`, :func:`observed_order`,
:func:`cheapest_meeting`; unit-tested).

Nothing here depends on a scene kind: what is particular to a kind is asked
of its case (``run.scene.case``).
"""
from __future__ import annotations

import html
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["pareto_front", "observed_order", "meets_at_finer", "cheapest_meeting"]

#: Float format of every CSV table (fixed, so rebuilds are byte-identical).
FLOAT_FORMAT = "%.6g"
DPI = 100
LAW_ORDER = {"none": 0, "pfs": 1, "cfs": 2}
LAW_LABEL = {"none": "scale 1", "pfs": "PFS", "cfs": "CFS"}
#: Numerical settings that tell runs apart (with the effects).
NUMERICS = ("integrator", "riemann", "muscl", "limiter", "renormalization", "shifting",
            "cfl", "eta")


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


def _setting_label(run, keys) -> str:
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
    for k in NUMERICS:
        if len({repr(r.scene.data["numerics"].get(k)) for r in runs}) > 1:
            keys.append(k)
    return keys


def _axis_name(column: str) -> str:
    return column[5:] if column.startswith("axis_") else column


def _slug(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", s).strip("_") or "x"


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


def _cmap(n):
    from matplotlib import colormaps
    cm = colormaps["viridis"]
    return [cm(0.85 * k / max(n - 1, 1)) for k in range(n)]


# --------------------------------------------------------------------------
# runs: full scale, variants, convergence groups


def _full_scale(run, rho_l_fs: float):
    """The run's probe trace at full scale (analysis.full_scale): (t, gauge Pa)."""
    from sphimpact.workflow.analysis import full_scale
    rho_l = run.scene.data["phases"]["liquid"]["rho0"]
    return full_scale(run.time, run.pressure, run.p0, run.scale, rho_l, rho_l_fs)


def _variant_key(sweep, run) -> tuple:
    """Identifies a run's variant within its base case: the campaign axis
    values, which Froude-scaled runs copy from their scale-1 run."""
    return (str(run.row["base_case"]),) + tuple(repr(run.row.get(a)) for a in sweep.axes)


def _variant_title(sweep, run) -> str:
    extra = ", ".join(f"{_axis_name(a)} = {_fmt(run.row.get(a))}" for a in sweep.axes)
    return str(run.row["base_case"]) + (f" ({extra})" if extra else "")


def _first_pos(runs) -> int:
    return min(int(r.row.get("_pos", 0)) for r in runs)


def _case_title(r0, name=None) -> str:
    """'<case> (<law>[ 1:ratio])', the case being ``name`` or the run's base case."""
    return (f"{r0.row['base_case'] if name is None else name} ({LAW_LABEL.get(r0.law, r0.law)}"
            + (f" 1:{r0.ratio:g}" if r0.law != "none" else "") + ")")


#: the keys of a run's [refine] boxes (its resolution, with numerics.dx)
_BOX_KEYS = re.compile(r"refine\.(dx|[xyz]_lo|[xyz]_hi)$")


def resolution(run) -> float:
    """A run's resolution: its finest spacing, numerics.dx on a uniform lattice,
    the finest [refine] box's on a graded one (docs/METHOD.md §2.8)."""
    from sphimpact.config.refine import finest_spacing
    return float(finest_spacing(run.scene.data))


def _convergence_groups(runs):
    """Groups of runs that differ only by their resolution (at least two),
    coarsest first: by numerics.dx on uniform lattices; on graded lattices of
    one base numerics.dx by their [refine] boxes, the resolution being the
    finest box's spacing (uniform and graded runs are not mixed)."""
    groups = {}
    for r in runs:
        graded = bool(r.scene.data.get("refine", {}).get("dx"))
        phys = tuple(kv for kv in r.physics() if not _BOX_KEYS.match(kv[0]))
        key = (str(r.row["base_case"]), r.law, phys, r.numerics(), r.dx if graded else None)
        groups.setdefault(key, []).append(r)
    out = []
    for key, grp in groups.items():
        if len({resolution(r) for r in grp}) >= 2:
            out.append(sorted(grp, key=lambda r: -resolution(r)))
    return sorted(out, key=_first_pos)
