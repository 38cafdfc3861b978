"""The report page drawn by a headless browser (sphimpact/report/screenshot.py).

Reference: a page of known layout (a 600 x 300 px block of one colour on a
white page): the PNG the browser writes has the window's size, and its
pixels there are that colour. Skipped where no Chromium is installed (CI
machines need not have one; the shipped reports' screenshots were made
where it is)."""
from __future__ import annotations

import subprocess
import sys

import matplotlib.image as mpimg
import numpy as np
import pytest

from sphimpact.report.screenshot import find_browser, png_size, screenshot


def test_png_size_reads_the_header(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    mpimg.imsave(tmp_path / "a.png", np.zeros((30, 70, 3)))
    assert png_size(tmp_path / "a.png") == (70, 30)
    (tmp_path / "b.png").write_bytes(b"not a png at all, but long enough")
    with pytest.raises(ValueError):
        png_size(tmp_path / "b.png")


def test_screenshot_option_refuses_a_non_png_name(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "sphimpact", "report", str(tmp_path),
                           "--screenshot", str(tmp_path / "page.jpg")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "--screenshot" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "page.jpg").exists()


@pytest.mark.skipif(find_browser() is None, reason="no headless Chromium on this machine")
def test_headless_browser_draws_the_page(tmp_path):
    page = tmp_path / "index.html"
    page.write_text('<html><body style="margin:0;background:#fff">'
                    '<div style="width:600px;height:300px;background:rgb(200,30,40)"></div>'
                    '</body></html>', encoding="utf-8")
    out = screenshot(page, tmp_path / "shot.png", width=800, height=500)
    assert png_size(out) == (800, 500)
    img = mpimg.imread(out)[..., :3]
    # inside the block: its colour (PNG 8 bit: 1/255); outside: white
    assert np.allclose(img[150, 300], [200 / 255, 30 / 255, 40 / 255], atol=1.5 / 255)
    assert np.allclose(img[400, 700], [1.0, 1.0, 1.0], atol=1.5 / 255)
    assert not list(tmp_path.glob(".*part*"))
