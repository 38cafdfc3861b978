"""Field pictures of 2D runs (sphimpact/report/fields.py): a small falling-patch
run drawn at its snapshots, coloured by gauge pressure and by speed on
separate liquid and gas scales, the interface drawn, and animated."""
from __future__ import annotations

import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
from sphimpact.io.store import read_run, write_run
from sphimpact.report import fields
from sphimpact.report.common import _Figures

# the export test's run (same effect set, compiled once per session)
PATCH = ["numerics.dx=0.25", "numerics.t_end=0.02", "output.snapshot_every=0.005"]


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    return write_run(simulate(load_scene("falling_patch_2d", PATCH)),
                     tmp_path_factory.mktemp("fields") / "patch.nc")


def test_scales_are_per_phase(run_file):
    ds = read_run(run_file)
    p0 = float(ds.attrs["p0"])
    snaps = [fields.load_snapshot(run_file, k) for k in range(ds.sizes["snapshot"])]
    lim = fields.scales(snaps, p0)
    liquid = ds["phase"].values == list(ds["phase_name"].values).index("liquid")
    gauge = np.abs(ds["p"].values - p0)
    speed = np.hypot(ds["u"].values, ds["v"].values)
    assert lim["liquid"] == (gauge[liquid].max(), speed[liquid].max())
    assert lim["gas"] == (gauge[~liquid].max(), speed[~liquid].max())


def test_mirror_image_doubles_the_half_tank(run_file):
    s = fields.load_snapshot(run_file, 2)
    m = fields.mirrored_snapshot(run_file, 2, True)
    n = s["x"].size
    assert m["x"].size == 2 * n
    assert np.array_equal(m["x"][n:], -s["x"]) and np.array_equal(m["u"][n:], -s["u"])
    assert np.array_equal(m["p"][n:], s["p"])


def test_interface_line_is_drawn(run_file):
    from matplotlib.figure import Figure
    s = fields.mirrored_snapshot(run_file, 0, True)
    ax = Figure().subplots()
    art = fields.draw(ax, s, 1e5, "pressure", fields.scales([s], 1e5), 1.0)
    assert set(art) == {"gas", "liquid", "interface"}
    # the contour of the initial 10 m x 5 m patch (bottom at the drop height),
    # within one particle spacing (the 0.5 level lies between the last liquid
    # and the first gas particle)
    verts = np.concatenate([p.vertices for p in art["interface"].get_paths() if len(p.vertices)])
    scene = load_scene("falling_patch_2d", PATCH)
    z0 = scene.get("geometry.drop_height")
    assert verts[:, 1].min() == pytest.approx(z0, abs=0.25)
    assert verts[:, 1].max() == pytest.approx(z0 + scene.get("geometry.patch_height"), abs=0.25)
    assert np.abs(verts[:, 0]).max() == pytest.approx(0.5 * scene.get("geometry.patch_width"),
                                                      abs=0.25)


def test_figure_and_animation_files(run_file, tmp_path):
    from PIL import Image
    figs = _Figures(tmp_path, "f")
    ks = list(range(5))
    snaps = [fields.mirrored_snapshot(run_file, k, True) for k in ks]
    html = fields.field_figure(figs, "fields", snaps, 1e5, (-10, 10, 0, 8), 0.25, "t", "c", "a")
    assert 'src="f/fields.png"' in html and (tmp_path / "f" / "fields.png").is_file()
    html = fields.animation(figs, "anim", run_file, ks, 1e5, (-10, 10, 0, 8), 0.25, True, "t")
    gif = tmp_path / "f" / "anim.gif"
    assert 'src="f/anim.gif"' in html and gif.is_file()
    with Image.open(gif) as im:
        assert im.n_frames == len(ks)


def test_markers_follow_each_particle_volume(run_file):
    """A marker is a square MARKER_SIDE times the particle's own side sqrt(omega) (points
    at the panel's scale), so expanded gas particles get bigger squares and the
    tiling has no gaps; the mirror image keeps the sizes."""
    s = fields.mirrored_snapshot(run_file, 2, True)
    ppm = 10.0
    ms = fields.marker_sizes(s, ppm, 0.25)
    assert ms.shape == s["x"].shape
    np.testing.assert_allclose(ms, np.maximum(0.05, (fields.MARKER_SIDE * np.sqrt(s["volume"]) * ppm) ** 2),
                               rtol=1e-14)
    n = ms.size // 2
    assert np.array_equal(ms[:n], ms[n:])
    no_volume = {k: v for k, v in s.items() if k != "volume"}
    assert np.all(fields.marker_sizes(no_volume, ppm, 0.25) == (fields.MARKER_SIDE * 0.25 * ppm) ** 2)
