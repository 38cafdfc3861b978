"""The generated reports shipped under reports/ name no path outside the
repository (a report names the sweep directory it was made from as given on
the command line, so a shipped one must be made with a relative path: `cd`
to the directory holding the sweeps and the repository, then `sphimpact report
sweeps/NAME --out <repo>/reports/NAME`), and every page links only to files
that are there."""
import re
from pathlib import Path

import pytest

REPORTS = Path(__file__).resolve().parents[2] / "reports"
PAGES = sorted(REPORTS.glob("*/index.html"))
# an absolute POSIX path under a usual top-level directory (not a URL's //host/...)
ABSOLUTE = re.compile(r"(?<![\w:/.])/(?:home|work|tmp|root|mnt|Users|var|opt|srv)/")


def test_there_are_shipped_reports():
    assert len(PAGES) >= 10


@pytest.mark.parametrize("page", PAGES, ids=[p.parent.name for p in PAGES])
def test_report_names_no_outside_path_and_links_resolve(page):
    files = [page] + sorted(page.parent.rglob("*.csv"))
    for f in files:
        text = f.read_text(encoding="utf-8", errors="replace")
        m = ABSOLUTE.search(text)
        assert m is None, f"{f.relative_to(REPORTS)}: {text[max(0, m.start() - 40):m.end() + 40]!r}"
    html = page.read_text(encoding="utf-8")
    for ref in re.findall(r'(?:href|src)="([^"#:]+)"', html):
        assert (page.parent / ref).exists(), f"{page.relative_to(REPORTS)} links {ref}"
