"""Field pictures of 2D runs (docs/METHOD.md §7.7), like the paper's Figs 8
and 13: the particles coloured by gauge pressure and by velocity magnitude,
with the gas-liquid interface drawn, at chosen instants; and an animation of
a time window.

Pressure (p - p0) uses a diverging colour map centred on zero, with
separate scales for the liquid and the gas (the paper's remark: the gas
pressures are orders of magnitude below the liquid's near an impact, one
scale would show the gas as uniform). Velocity magnitude also has one scale
per phase (the escaping gas is ~20 times faster than the liquid). The
interface is the 0.5 contour of the liquid indicator over a Delaunay
triangulation of the particle positions (matplotlib.tri). Half-tank runs
(``mirror_x``) are drawn with their mirror image x -> -x.

The animation is a GIF through matplotlib's Pillow writer (Pillow is a
matplotlib dependency); when no writer is available it is skipped with a
note on the page.
"""
from __future__ import annotations

import math

import numpy as np

#: Colour maps: gauge pressure (diverging, one per phase), speed (one per phase).
PRESSURE_CMAPS = {"liquid": "RdBu_r", "gas": "PuOr_r"}
SPEED_CMAPS = {"liquid": "viridis", "gas": "magma"}
#: Marker side over the particle's own side sqrt(volume) (marker_sizes).
MARKER_SIDE = 1.5


def load_snapshot(path, k: int) -> dict:
    """Positions, velocities, pressures and phase ids of snapshot k of a run file."""
    from sphimpact.io.store import read_run
    ds = read_run(path, load=False)
    try:
        out = {v: np.asarray(ds[v].values[k], dtype=float)
               for v in ("x", "y", "u", "v", "p", "volume")}
        out["phase"] = np.asarray(ds["phase"].values[k])
        out["phase_names"] = [str(n) for n in ds["phase_name"].values]
        out["t"] = float(ds["snapshot_time"].values[k])
    finally:
        ds.close()
    return out


def snapshot_times(path) -> np.ndarray:
    from sphimpact.io.store import read_run
    ds = read_run(path, load=False)
    try:
        return np.asarray(ds["snapshot_time"].values, dtype=float)
    finally:
        ds.close()


def _mirrored(snap: dict, mirror_x: bool, mirror_y: bool = False) -> dict:
    """The snapshot with its mirror images x -> -x (mirror_x) and y -> -y
    (mirror_y; both: the four quadrants of a quarter model)."""
    for on, (c, w) in ((mirror_x, ("x", "u")), (mirror_y, ("y", "v"))):
        if not on:
            continue
        out = dict(snap)
        for v in ("x", "y", "u", "v", "p", "phase", "volume"):
            if v in snap:
                out[v] = np.concatenate((snap[v], -snap[v] if v in (c, w) else snap[v]))
        snap = out
    return snap


def merge_into_gas(snap: dict, name: str = "pocket") -> dict:
    """The snapshot with phase ``name`` (a gas marked as a phase of its own, e.g.
    an entrapped pocket) drawn as the gas: the pictures know liquid and gas."""
    names = snap["phase_names"]
    if name in names and "gas" in names:
        snap = dict(snap)
        ph = np.asarray(snap["phase"]).copy()
        ph[ph == names.index(name)] = names.index("gas")
        snap["phase"] = ph
    return snap


def _liquid_mask(snap: dict) -> np.ndarray:
    names = snap["phase_names"]
    gas = names.index("gas") if "gas" in names else -1
    return snap["phase"] != gas


def interface_line(ax, snap: dict, liquid: np.ndarray) -> None:
    """The 0.5 contour of the liquid indicator (black line; its ContourSet), if
    both phases are present (else None)."""
    if liquid.all() or not liquid.any():
        return None
    import matplotlib.tri as mtri
    tri = mtri.Triangulation(snap["x"], snap["y"])
    return ax.tricontour(tri, liquid.astype(float), levels=[0.5], colors="k", linewidths=0.7)


def scales(snaps: list[dict], p0: float) -> dict:
    """Common colour limits over snapshots: per phase the largest |p - p0| and speed."""
    out = {}
    for ph in ("liquid", "gas"):
        pmax, smax = 0.0, 0.0
        for s in snaps:
            sel = _liquid_mask(s) if ph == "liquid" else ~_liquid_mask(s)
            if sel.any():
                pmax = max(pmax, float(np.max(np.abs(s["p"][sel] - p0))))
                smax = max(smax, float(np.max(np.hypot(s["u"][sel], s["v"][sel]))))
        out[ph] = (pmax or 1.0, smax or 1.0)
    return out


def marker_sizes(snap: dict, points_per_m: float, dx: float) -> np.ndarray:
    """Scatter marker areas (points^2), one per particle: a square of 1.5 times
    the particle's own side sqrt(volume) (its initial spacing dx for a snapshot
    without volumes), so that the particles tile the panel where the gas has
    expanded, and the page shows no white gaps that are not holes (a shifted,
    irregular arrangement needs the overlap: 1.15 left gaps)."""
    side = np.sqrt(snap["volume"]) if "volume" in snap else np.full(snap["x"].size, dx)
    return np.maximum(0.05, (MARKER_SIDE * side * points_per_m) ** 2)


def draw(ax, snap: dict, p0: float, what: str, lim: dict, marker_size):
    """One panel: the particles of ``snap`` coloured by ``what`` ("pressure" or
    "speed") on the per-phase scales ``lim``, markers of area ``marker_size``
    (points^2: one value, or one per particle, see marker_sizes); returns the
    scatter artists by phase and the interface contour ("interface")."""
    liquid = _liquid_mask(snap)
    sizes = np.broadcast_to(np.asarray(marker_size, dtype=float), liquid.shape)
    art = {}
    for ph, sel in (("gas", ~liquid), ("liquid", liquid)):
        if not sel.any():
            continue
        if what == "pressure":
            vals, vmax = snap["p"][sel] - p0, lim[ph][0]
            kw = {"cmap": PRESSURE_CMAPS[ph], "vmin": -vmax, "vmax": vmax}
        else:
            vals, vmax = np.hypot(snap["u"][sel], snap["v"][sel]), lim[ph][1]
            kw = {"cmap": SPEED_CMAPS[ph], "vmin": 0.0, "vmax": vmax}
        art[ph] = ax.scatter(snap["x"][sel], snap["y"][sel], c=vals, s=sizes[sel], marker="s",
                             linewidths=0, rasterized=True, **kw)
    line = interface_line(ax, snap, liquid)
    if line is not None:
        art["interface"] = line
    ax.set_aspect("equal")
    return art


def _colorbars(fig, axes_row, art: dict, what: str) -> None:
    unit = "gauge pressure [kPa]" if what == "pressure" else "speed [m/s]"
    for ph in ("liquid", "gas"):
        if ph in art:
            cb = fig.colorbar(art[ph], ax=axes_row, shrink=0.85, pad=0.01, aspect=25)
            cb.set_label(f"{ph} {unit}", fontsize=7)
            cb.ax.tick_params(labelsize=6)
            if what == "pressure":
                from matplotlib.ticker import FuncFormatter
                cb.ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v / 1e3:g}"))


def field_figure(figs, name: str, snaps: list[dict], p0: float, box, dx: float, title: str,
                 caption: str, alt: str) -> str:
    """A figure of len(snaps) columns (instants) and two rows (gauge pressure,
    speed); ``box`` = (x0, x1, y0, y1) of the drawn domain."""
    n = len(snaps)
    width = 2.6 * n + 1.6
    x0, x1, y0, y1 = box
    panel_h = 2.6 * (y1 - y0) / (x1 - x0)
    fig = figs.figure(width, 2 * panel_h + 1.0)
    axs = fig.subplots(2, n, sharex=True, sharey=True, squeeze=False)
    lim = scales(snaps, p0)
    ppm = 2.6 * 72.0 / (x1 - x0)        # points per metre of a panel
    arts = [{}, {}]
    for c, s in enumerate(snaps):
        ms = marker_sizes(s, ppm, dx)
        for r, what in enumerate(("pressure", "speed")):
            ax = axs[r][c]
            arts[r] = draw(ax, s, p0, what, lim, ms) or arts[r]
            ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], "k-", lw=0.6)
            ax.set_xlim(x0, x1)
            ax.set_ylim(y0, y1)
            ax.tick_params(labelsize=6)
        axs[0][c].set_title(f"t = {s['t']:.3f} s", fontsize=8)
        axs[1][c].set_xlabel("x  [m]", fontsize=7)
    for r in range(2):
        axs[r][0].set_ylabel("y  [m]", fontsize=7)
    for r, what in enumerate(("pressure", "speed")):
        _colorbars(fig, list(axs[r]), arts[r], what)
    fig.suptitle(title, fontsize=9)
    return figs.save_fig(fig, name, alt, caption)


def animation(figs, name: str, path, ks: list[int], p0: float, box, dx: float, mirror_x: bool,
              title: str) -> str:
    """A GIF of snapshots ``ks`` (gauge pressure and speed side by side, fixed
    scales over the frames); returns its HTML, or a note when no writer is there."""
    from matplotlib import animation as manim
    from sphimpact.report.common import _esc
    if not manim.writers.is_available("pillow"):
        return ('<p class="note">Animation skipped: matplotlib has no GIF writer here '
                '(Pillow missing).</p>')
    snaps = [merge_into_gas(_mirrored(load_snapshot(path, k), mirror_x)) for k in ks]
    lim = scales(snaps, p0)
    x0, x1, y0, y1 = box
    panel_w = 3.4
    fig = figs.figure(2 * panel_w + 1.4, panel_w * (y1 - y0) / (x1 - x0) + 0.8)
    axs = fig.subplots(1, 2, sharey=True)
    ppm = panel_w * 72.0 / (x1 - x0)

    def frame(i):
        arts = []
        ms = marker_sizes(snaps[i], ppm, dx)
        for ax, what in zip(axs, ("pressure", "speed")):
            ax.clear()
            arts.append(draw(ax, snaps[i], p0, what, lim, ms))
            ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], "k-", lw=0.6)
            ax.set_xlim(x0, x1)
            ax.set_ylim(y0, y1)
            ax.tick_params(labelsize=6)
            ax.set_title(f"{'gauge pressure' if what == 'pressure' else 'speed'}, "
                         f"t = {snaps[i]['t']:.3f} s", fontsize=8)
        return arts

    arts0 = frame(0)
    for ax, what, art in zip(axs, ("pressure", "speed"), arts0):
        _colorbars(fig, ax, art, what)
    fig.suptitle(title, fontsize=9)
    anim = manim.FuncAnimation(fig, frame, frames=len(snaps), blit=False)
    fname = f"{name}.gif"
    anim.save(figs.dir / fname, writer=manim.PillowWriter(fps=6), dpi=72)
    rel = f"{figs.label}/{fname}"
    figs.files.append(rel)
    return (f'<figure><img src="{_esc(rel)}" alt="{_esc(title)} animation">'
            f"<figcaption>{_esc(title)}: {len(snaps)} snapshots from t = {snaps[0]['t']:.3f} "
            f"to {snaps[-1]['t']:.3f} s (6 frames/s; colour scales fixed over the frames, "
            "liquid and gas apart).</figcaption></figure>")


def frames_in(times: np.ndarray, window, max_frames: int) -> list[int]:
    """Indices of the snapshots inside window = (t0, t1), thinned evenly to
    at most max_frames."""
    lo, hi = window
    ks = [k for k in range(times.size) if lo - 1e-9 <= times[k] <= hi + 1e-9]
    if len(ks) > max_frames:
        ks = ks[::math.ceil(len(ks) / max_frames)]
    return ks


def nearest(times: np.ndarray, wanted) -> list[int]:
    """Indices of the snapshots nearest to each wanted time (duplicates removed, in order)."""
    out = []
    for t in wanted:
        if times.size:
            k = int(np.argmin(np.abs(times - t)))
            if k not in out:
                out.append(k)
    return out


def mirrored_snapshot(path, k: int, mirror_x: bool, mirror_y: bool = False) -> dict:
    return _mirrored(load_snapshot(path, k), mirror_x, mirror_y)


__all__ = ["field_figure", "animation", "frames_in", "nearest", "mirrored_snapshot",
           "snapshot_times", "load_snapshot", "scales", "draw", "interface_line",
           "marker_sizes", "merge_into_gas"]
