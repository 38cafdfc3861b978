"""ParaView export (sphimpact/io/vtk.py, `sphimpact export`): a small 2D and a
1D run exported, read back with meshio (and with VTK's
vtkXMLUnstructuredGridReader, the reader ParaView uses for .vtu, where the
``vtk`` package is installed), compared with the netCDF file: particle
counts, every field, the times of the .pvd collection. Values must be
equal exactly: both files hold the same float64 numbers (binary, no text
round-off)."""
from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
from sphimpact.errors import InputError
from sphimpact.io import vtk as vtkexport
from sphimpact.io.store import read_run, write_run

meshio = pytest.importorskip("meshio")

# 2,400 particles (dx = 0.25 m half tank), 0.02 s, 5 snapshots: the effect set
# of the default 2D scene, compiled once per test session.
PATCH = ["numerics.dx=0.25", "numerics.t_end=0.02", "output.snapshot_every=0.005"]


@pytest.fixture(scope="module")
def patch_file(tmp_path_factory):
    return write_run(simulate(load_scene("falling_patch_2d", PATCH)),
                     tmp_path_factory.mktemp("vtk") / "patch.nc")


@pytest.fixture(scope="module")
def column_file(tmp_path_factory):
    return write_run(simulate(load_scene("gas_column_1d", ["numerics.t_end=0.01",
                                                           "output.snapshot_every=0.004"])),
                     tmp_path_factory.mktemp("vtk1") / "column.nc")


def pvd_entries(path: Path) -> list[tuple[float, str]]:
    root = ET.parse(path).getroot()
    assert root.get("type") == "Collection"
    return [(float(e.get("timestep")), e.get("file")) for e in root.iter("DataSet")]


def check_against_netcdf(ex, ds, dim: int, ks):
    times = ds["snapshot_time"].values
    entries = pvd_entries(ex.pvd)
    assert [t for t, _ in entries] == [float(times[k]) for k in ks]
    n = ds.sizes["particle"]
    p0 = float(ds.attrs["p0"])
    for (t, name), k in zip(entries, ks):
        m = meshio.read(ex.pvd.parent / name)
        assert m.points.shape == (n, 3)
        coords = ("x", "y", "z")
        for a in range(3):
            want = ds[coords[a]].values[k] if a < dim else np.zeros(n)
            assert np.array_equal(m.points[:, a], want)
        assert [c.type for c in m.cells] == ["vertex"] and len(m.cells[0].data) == n
        pd = m.point_data
        assert np.array_equal(pd["pressure [Pa]"], ds["p"].values[k])
        assert np.array_equal(pd["gauge_pressure [Pa]"], ds["p"].values[k] - p0)
        assert np.array_equal(pd["density [kg m-3]"], ds["rho"].values[k])
        assert np.array_equal(pd["smoothing_length [m]"], ds["h"].values[k])
        assert np.array_equal(pd[f"mass [{ds['mass'].attrs['units']}]"], ds["mass"].values[k])
        assert np.array_equal(pd[f"volume [{ds['volume'].attrs['units']}]"],
                              ds["volume"].values[k])
        vel = pd["velocity [m s-1]"]
        for a, v in enumerate(("u", "v", "w")):
            assert np.array_equal(vel[:, a], ds[v].values[k] if a < dim else np.zeros(n))
        speed = np.sqrt(sum(ds[v].values[k] ** 2 for v in ("u", "v", "w")[:dim]))
        assert np.array_equal(pd["speed [m s-1]"], speed)
        assert pd["phase"].dtype == np.int32
        assert np.array_equal(pd["phase"], ds["phase"].values[k])
        assert np.array_equal(pd["particle_id"], np.arange(n))


def test_2d_run_exports_every_field_and_time_exactly(patch_file, tmp_path):
    ds = read_run(patch_file)
    ex = vtkexport.export_run(patch_file, tmp_path / "out")
    ks = list(range(ds.sizes["snapshot"]))
    assert len(ks) == 5
    check_against_netcdf(ex, ds, 2, ks)
    # the outline: the four tank edges, each on a wall (symmetry plane, right
    # wall, floor, roof of the half tank), as line cells
    w = meshio.read(ex.walls)
    assert [c.type for c in w.cells] == ["line"] and len(w.cells[0].data) == 4
    assert sorted(w.cell_data["wall"][0]) == [0, 1, 2, 3]
    scene = load_scene("falling_patch_2d", PATCH)
    assert w.points[:, 0].max() == pytest.approx(0.5 * scene.get("geometry.tank_width"))
    assert w.points[:, 1].max() == pytest.approx(scene.get("geometry.tank_height"))
    # nothing else left behind (no temporary file)
    assert sorted(p.name for p in ex.pvd.parent.iterdir()) == sorted(
        ["patch.pvd", "patch_walls.vtu"] + [f"patch_{k:04d}.vtu" for k in ks])


def test_1d_run_is_points_on_a_line(column_file, tmp_path):
    ds = read_run(column_file)
    ex = vtkexport.export_run(column_file, tmp_path / "out", every=2)
    n_snap = ds.sizes["snapshot"]
    ks = sorted(set(range(0, n_snap, 2)) | {n_snap - 1})     # every 2nd and the last
    check_against_netcdf(ex, ds, 1, ks)
    w = meshio.read(ex.walls)
    types = {c.type: len(c.data) for c in w.cells}
    assert types == {"line": 1, "vertex": 2}                 # the tube and its two end walls
    assert sorted(w.points[w.cells[1].data[:, 0], 0]) == [0.0, 15.0]


def test_read_back_by_vtk_xml_reader(patch_file, tmp_path):
    """VTK's own reader (ParaView's for .vtu), where the vtk package is installed."""
    vtk = pytest.importorskip("vtk")
    from vtk.util.numpy_support import vtk_to_numpy
    ds = read_run(patch_file)
    ex = vtkexport.export_run(patch_file, tmp_path / "out", fields=["p", "u"])
    t, name = pvd_entries(ex.pvd)[-1]
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(ex.pvd.parent / name))
    reader.Update()
    grid = reader.GetOutput()
    assert grid.GetNumberOfPoints() == ds.sizes["particle"]
    pd = grid.GetPointData()
    names = {pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())}
    assert names == {"pressure [Pa]", "velocity [m s-1]", "phase", "particle_id"}
    assert np.array_equal(vtk_to_numpy(pd.GetArray("pressure [Pa]")), ds["p"].values[-1])
    assert t == float(ds["snapshot_time"].values[-1])


def test_failed_export_leaves_no_collection(patch_file, tmp_path, monkeypatch):
    real = vtkexport._write_vtu
    calls = []

    def failing(path, *a, **k):
        calls.append(path)
        if len(calls) == 3:
            raise OSError("disk full")
        real(path, *a, **k)

    monkeypatch.setattr(vtkexport, "_write_vtu", failing)
    out = tmp_path / "out"
    with pytest.raises(OSError):
        vtkexport.export_run(patch_file, out)
    assert list(out.iterdir()) == []


def test_sweep_directory_exports_each_complete_run(patch_file, tmp_path):
    sw = tmp_path / "sw"
    (sw / "runs").mkdir(parents=True)
    os.link(patch_file, sw / "runs" / "abc.nc")
    (sw / "index.csv").write_text("case,run_id,status\nR1,abc,complete\nR2,def,pending\n")
    done = vtkexport.export_sweep(sw, tmp_path / "out")
    assert list(done) == ["R1"]
    assert (tmp_path / "out" / "R1" / "R1.pvd").is_file()


def test_bad_inputs_are_refused():
    with pytest.raises(InputError, match="--fields"):
        vtkexport.parse_fields("pressure,vorticity")
    assert vtkexport.parse_fields("p,rho,speed") == ["pressure", "density", "speed"]
    with pytest.raises(InputError, match="RUN"):
        vtkexport.export_run("missing.nc", "out")


def test_cli_export_and_one_line_errors(patch_file, tmp_path, clean_env):
    out = tmp_path / "cli"
    cmd = [sys.executable, "-m", "sphimpact", "export", str(patch_file), "--vtk", str(out),
           "--every", "2", "--fields", "p,speed"]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=clean_env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "3 snapshots of 2,400 particles" in proc.stdout
    assert len(pvd_entries(out / "patch.pvd")) == 3
    for args, word in ((["--fields", "vorticity"], "--fields"), ([], "no such run file")):
        bad = [sys.executable, "-m", "sphimpact", "export",
               str(patch_file if args else tmp_path / "nope.nc"), "--vtk", str(tmp_path / "x")]
        proc = subprocess.run(bad + args, capture_output=True, text=True, env=clean_env,
                              timeout=300)
        assert proc.returncode == 2 and word in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1
        assert not (tmp_path / "x").exists()
