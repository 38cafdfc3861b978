"""A picture of a report page as a browser draws it: headless Chromium
(``chromium --headless --screenshot``), so that a report's layout, figures and
tables can be checked without a screen (issue: "a screenshot of the report
page checked in a headless browser").

Chromium is not a dependency: :func:`find_browser` looks for it on the PATH
(Debian's ``chromium``, ``chromium-browser``, ``google-chrome``) or in
``$SPHIMPACT_BROWSER``; without one, :func:`screenshot` raises
:class:`BrowserMissing` and the CLI says so in one line. The browser runs
with a fresh profile and no network services (the flags below), on the
``file://`` page; the PNG is written to a temporary name and renamed when
complete.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

__all__ = ["BrowserMissing", "find_browser", "screenshot", "png_size"]

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

#: Headless, sandbox-free (root in a container), no GPU, no background services
#: (a closed network refuses them), a new empty profile per call.
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars")


class BrowserMissing(RuntimeError):
    pass


def find_browser() -> str | None:
    """The browser executable: $SPHIMPACT_BROWSER, else the first of BROWSERS on the PATH."""
    env = os.environ.get("SPHIMPACT_BROWSER")
    if env:
        return env if shutil.which(env) else None
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    return None


def png_size(path) -> tuple[int, int]:
    """(width, height) of a PNG file, from its IHDR chunk."""
    head = Path(path).read_bytes()[:24]
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        raise ValueError(f"{path} is not a PNG file")
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def screenshot(page, out, width: int = 1280, height: int = 4000, timeout: float = 120.0) -> Path:
    """Draw ``page`` (an HTML file) in headless Chromium into the PNG ``out``
    (width x height CSS pixels: the top of the page). Returns out."""
    browser = find_browser()
    if browser is None:
        raise BrowserMissing("no headless browser found (install Debian's chromium, or set "
                             "SPHIMPACT_BROWSER to a Chromium/Chrome executable)")
    page = Path(page).resolve()
    out = Path(out)
    with tempfile.TemporaryDirectory(prefix="sphimpact-browser-") as profile:
        tmp = out.with_name(f".{out.name}.part.png")
        cmd = [browser, *FLAGS, f"--user-data-dir={profile}", f"--screenshot={tmp}",
               f"--window-size={width},{height}", page.as_uri()]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        if proc.returncode != 0 or not tmp.is_file():
            tmp.unlink(missing_ok=True)
            last = (proc.stderr.strip().splitlines() or ["no output"])[-1]
            raise RuntimeError(f"{Path(browser).name} exited with {proc.returncode}: {last}")
        os.replace(tmp, out)
    return out
