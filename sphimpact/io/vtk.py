"""ParaView export of a stored run (``sphimpact export RUN.nc --vtk DIR``).

What is written, for a run file ``R1.nc`` (docs/METHOD.md §7.7):

    DIR/R1.pvd            the time series: a ParaView data collection (PVD)
                          listing one file per snapshot with its simulated time
    DIR/R1_0000.vtu ...   one VTK XML unstructured grid per snapshot: the
                          particles as points (VTK_VERTEX cells) with their
                          fields as point data
    DIR/R1_walls.vtu      the domain outline and the walls (line cells in 2D,
                          points in 1D), cell data ``wall`` = wall index
                          (-1: an outline edge on no wall)

Points are 3D as VTK wants them (1D: (x, 0, 0), 2D: (x, y, 0)), so a 1D run
is points on a line and a later 3D run needs nothing new. Field names carry
their units in brackets, as ParaView shows them: ``pressure [Pa]``,
``gauge_pressure [Pa]`` (p - p0 of the run), ``density [kg m-3]``,
``velocity [m s-1]`` (3 components), ``speed [m s-1]``, ``mass [kg m-1]``
(units of the stored file: per unit depth in 2D, per unit area in 1D),
``volume [m2]``, ``smoothing_length [m]``; ``phase`` (int32, the phase id:
its names are listed in the PVD file's comment and on the command line)
and ``particle_id`` (int64, the particle's index in the netCDF file) are
always written. The values are the netCDF file's float64 values, exactly.

Library: meshio (maintained, pure Python with numpy only; it reads back
what it writes, which the tests use). The files are the XML formats of
ParaView's readers: ``.vtu`` is read by vtkXMLUnstructuredGridReader (checked
by the tests when the ``vtk`` package is installed), ``.pvd`` by ParaView's
PVD reader (plain XML, written here: meshio has no PVD writer).

Decomposed and swept runs are ordinary run files (rank 0 writes the whole
particle set), so they export the same way; a sweep directory exports each
complete run into ``DIR/<case>/``. Files are written under temporary names
and renamed when all are complete, the PVD file last: an interrupted export
leaves no collection that looks finished.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from sphimpact.errors import InputError

__all__ = ["FIELDS", "export_run", "export_sweep", "Exported", "wall_outline"]

#: Exportable fields: name -> (alias netCDF names, description). The VTK array
#: name is "<name> [<units>]" with the units of the run file.
FIELDS = {
    "pressure": (("p",), "absolute pressure"),
    "gauge_pressure": ((), "pressure minus the run's p0"),
    "density": (("rho",), "density"),
    "velocity": (("u", "v", "w"), "velocity vector (3 components)"),
    "speed": ((), "velocity magnitude"),
    "mass": ((), "particle mass"),
    "volume": ((), "particle volume"),
    "smoothing_length": (("h",), "smoothing length"),
}
_ALIASES = {a: name for name, (aliases, _) in FIELDS.items() for a in aliases}
_COORDS = ("x", "y", "z")
_VELS = ("u", "v", "w")


@dataclass
class Exported:
    """What one export wrote."""
    pvd: Path
    walls: Path
    snapshots: list = field(default_factory=list)   # (time, file) pairs
    n_particles: int = 0
    fields: list = field(default_factory=list)      # VTK array names


def parse_fields(text) -> list[str]:
    """The ``--fields`` list (comma-separated names or netCDF aliases, or a
    list of them) as field names; None or empty: every field."""
    if not text:
        return list(FIELDS)
    out = []
    for raw in (text.split(",") if isinstance(text, str) else text):
        name = raw.strip()
        name = _ALIASES.get(name, name)
        if name not in FIELDS:
            raise InputError("--fields", f"unknown field {raw.strip()!r}; choose from "
                                         f"{', '.join(FIELDS)} (or p, rho, u, h)")
        if name not in out:
            out.append(name)
    return out


def _units(ds, var: str) -> str:
    return str(ds[var].attrs.get("units", "1"))


def _point_data(ds, k: int, names: list[str], dim: int, p0: float) -> dict:
    """The VTK point arrays of snapshot k."""
    n = ds.sizes["particle"]
    out = {}
    for name in names:
        if name == "velocity":
            vel = np.zeros((n, 3))
            for a in range(dim):
                vel[:, a] = ds[_VELS[a]].values[k]
            out[f"velocity [{_units(ds, 'u')}]"] = vel
        elif name == "speed":
            s2 = sum(ds[_VELS[a]].values[k] ** 2 for a in range(dim))
            out[f"speed [{_units(ds, 'u')}]"] = np.sqrt(s2)
        elif name == "gauge_pressure":
            out[f"gauge_pressure [{_units(ds, 'p')}]"] = ds["p"].values[k] - p0
        else:
            var = {"pressure": "p", "density": "rho", "smoothing_length": "h"}.get(name, name)
            out[f"{name} [{_units(ds, var)}]"] = np.asarray(ds[var].values[k], dtype=np.float64)
    out["phase"] = np.asarray(ds["phase"].values[k], dtype=np.int32)
    out["particle_id"] = np.arange(n, dtype=np.int64)
    return out


def _points(ds, k: int, dim: int) -> np.ndarray:
    n = ds.sizes["particle"]
    pts = np.zeros((n, 3))
    for a in range(dim):
        pts[:, a] = ds[_COORDS[a]].values[k]
    return pts


def wall_outline(walls, lo, hi, tol: float = 1e-9):
    """The domain box [lo, hi] and the walls as (points (m, 3), line cells
    (l, 2), vertex cells (v, 1), wall index per line, wall index per vertex).

    Box edges are line cells (1D: one, 2D: four, 3D: twelve), tagged with
    the wall whose plane holds them (-1: none); in 2D a wall plane that
    crosses the box inside it is clipped to a segment; in 1D the walls are
    vertex cells at their points."""
    walls = np.asarray(walls, dtype=float)
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    d = lo.shape[0]
    corners = []
    for bits in range(2 ** d):
        corners.append([hi[a] if bits >> a & 1 else lo[a] for a in range(d)])
    corners = np.array(corners)
    edges = [(b, b | 1 << a) for b in range(2 ** d) for a in range(d) if not b >> a & 1]
    scale = max(float(np.max(hi - lo)), 1.0)

    def on_wall(pt_a, pt_b):
        for w in range(walls.shape[0]):
            p, nrm = walls[w, 0], walls[w, 1]
            if (abs(np.dot(nrm, pt_a - p)) < tol * scale
                    and abs(np.dot(nrm, pt_b - p)) < tol * scale):
                return w
        return -1

    pts = [list(c) for c in corners]
    lines, line_wall = [], []
    for a, b in edges:
        lines.append((a, b))
        line_wall.append(on_wall(corners[a], corners[b]))
    verts, vert_wall = [], []
    if d == 1:
        for w in range(walls.shape[0]):
            verts.append((len(pts),))
            vert_wall.append(w)
            pts.append([walls[w, 0, 0]])
    elif d == 2:
        for w in range(walls.shape[0]):
            if w in line_wall:
                continue
            seg = _clip_line(walls[w, 0], walls[w, 1], lo, hi)
            if seg is not None:
                lines.append((len(pts), len(pts) + 1))
                line_wall.append(w)
                pts.extend([list(seg[0]), list(seg[1])])
    p3 = np.zeros((len(pts), 3))
    for i, q in enumerate(pts):
        p3[i, :d] = q
    return (p3, np.array(lines, dtype=np.int64).reshape(-1, 2),
            np.array(verts, dtype=np.int64).reshape(-1, 1),
            np.array(line_wall, dtype=np.int32), np.array(vert_wall, dtype=np.int32))


def _clip_line(p, nrm, lo, hi):
    """The segment of the 2D line {x: n.(x - p) = 0} inside the box (Liang-Barsky), or None."""
    t_dir = np.array([-nrm[1], nrm[0]])
    t0, t1 = -math.inf, math.inf
    for a in range(2):
        if abs(t_dir[a]) < 1e-15:
            if not lo[a] - 1e-12 <= p[a] <= hi[a] + 1e-12:
                return None
            continue
        ta, tb = (lo[a] - p[a]) / t_dir[a], (hi[a] - p[a]) / t_dir[a]
        t0, t1 = max(t0, min(ta, tb)), min(t1, max(ta, tb))
    if not t0 < t1:
        return None
    return p + t0 * t_dir, p + t1 * t_dir


def _walls_of(ds):
    """(walls, domain lo, domain hi) of a stored run: its case rebuilds the
    setup from the resolved scene stored in the file."""
    from sphimpact.workflow.analysis import scene_of
    scene = scene_of(ds)
    setup = scene.case.build(scene)
    return setup.walls, setup.domain_lo, setup.domain_hi


def _write_vtu(path: Path, points, cells, point_data=None, cell_data=None) -> None:
    import meshio
    mesh = meshio.Mesh(points, cells, point_data=point_data or {}, cell_data=cell_data or {})
    meshio.write(str(path), mesh, file_format="vtu", binary=True, compression="zlib")


def _pvd_text(entries, comment: str) -> str:
    lines = ['<?xml version="1.0"?>',
             f"<!-- {escape(comment)} -->",
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for t, name in entries:
        lines.append(f'    <DataSet timestep="{t!r}" group="" part="0" file={quoteattr(name)}/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    return "\n".join(lines)


def _selected(n_snap: int, every: int) -> list[int]:
    """Snapshots 0, every, 2 every, ... and always the last."""
    ks = list(range(0, n_snap, every))
    if n_snap and ks[-1] != n_snap - 1:
        ks.append(n_snap - 1)
    return ks


def export_run(path, out_dir, every: int = 1, fields: list[str] | None = None,
               stem: str | None = None) -> Exported:
    """Export one run file (see the module docstring); returns what was written."""
    from sphimpact.io.store import read_run
    path = Path(path)
    if every < 1:
        raise InputError("--every", f"must be a positive integer (got {every})")
    names = parse_fields(fields)
    if not path.is_file():
        raise InputError("RUN", f"no such run file {path}; give a .nc file written by "
                                "sphimpact run or a sweep directory")
    try:
        ds = read_run(path)
    except Exception as exc:
        raise InputError("RUN", f"{path} is not a readable sphimpact run file "
                                f"({type(exc).__name__}); give a complete .nc run file") from None
    if "x" not in ds or "snapshot" not in ds.dims or ds.sizes["snapshot"] == 0:
        raise InputError("RUN", f"{path} holds no particle snapshots; run it with "
                                "output.snapshot_every set")
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError("--vtk", f"{out_dir} exists and is not a directory; give a directory")
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = stem or path.stem
    dim = int(ds.attrs["dim"])
    p0 = float(ds.attrs["p0"])
    times = np.asarray(ds["snapshot_time"].values, dtype=np.float64)
    tag = f".tmp-{os.getpid()}"
    written: list[tuple[Path, Path]] = []     # (temporary, final)

    def target(name: str) -> Path:
        final = out_dir / name
        tmp = out_dir / f".{name}{tag}"
        written.append((tmp, final))
        return tmp

    entries, vtk_names = [], []
    try:
        walls, lo, hi = _walls_of(ds)
        pts, lines, verts, line_wall, vert_wall = wall_outline(walls, lo, hi)
        cells, wall_ids = [], []
        if len(lines):
            cells.append(("line", lines))
            wall_ids.append(line_wall)
        if len(verts):
            cells.append(("vertex", verts))
            wall_ids.append(vert_wall)
        walls_name = f"{stem}_walls.vtu"
        _write_vtu(target(walls_name), pts, cells, cell_data={"wall": wall_ids})
        vertex = [("vertex", np.arange(ds.sizes["particle"], dtype=np.int64)[:, None])]
        for k in _selected(len(times), every):
            name = f"{stem}_{k:04d}.vtu"
            data = _point_data(ds, k, names, dim, p0)
            vtk_names = list(data)
            _write_vtu(target(name), _points(ds, k, dim), vertex, point_data=data)
            entries.append((float(times[k]), name))
        phases = ", ".join(f"{i} = {n}" for i, n in enumerate(ds["phase_name"].values))
        comment = (f"sphimpact export of {path.name}: {len(entries)} snapshots, simulated time "
                   f"in seconds; phase ids: {phases}; p0 = {p0!r} Pa")
        pvd_tmp = target(f"{stem}.pvd")
        pvd_tmp.write_text(_pvd_text(entries, comment))
        for tmp, final in written:            # the PVD file is renamed last
            os.replace(tmp, final)
    except BaseException:
        for tmp, _ in written:
            tmp.unlink(missing_ok=True)
        raise
    return Exported(out_dir / f"{stem}.pvd", out_dir / walls_name,
                    [(t, out_dir / n) for t, n in entries], int(ds.sizes["particle"]), vtk_names)


def export_sweep(sweep_dir, out_dir, every: int = 1, fields: list[str] | None = None) -> dict:
    """Export every complete run of a sweep directory into ``out_dir/<case>/``;
    returns {case: Exported}."""
    import pandas as pd
    sweep_dir = Path(sweep_dir)
    index = sweep_dir / "index.csv"
    if not index.is_file():
        raise InputError("RUN", f"{sweep_dir} is a directory without index.csv; give a run "
                                "file or a sweep directory")
    table = pd.read_csv(index, dtype=str)
    out = {}
    for _, row in table.iterrows():
        if row.get("status") != "complete":
            continue
        run = sweep_dir / "runs" / f"{row['run_id']}.nc"
        out[row["case"]] = export_run(run, Path(out_dir) / row["case"], every, fields,
                                      stem=row["case"])
    if not out:
        raise InputError("RUN", f"{sweep_dir} has no complete run yet; run the sweep first")
    return out
