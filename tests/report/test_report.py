"""`sphimpact report`: the HTML report of sweep directories.

Two tiny sweeps are computed once for the module (1D gas column at
dx = 0.5 m, 0.8 s: R1 and R2 with their PFS/CFS cases; R1 at two
resolutions), a few seconds after the one-off numba compile. The report built
from them is checked as a reader meets it: every referenced file exists, the
CSV tables follow the index and are byte-identical on a rebuild, the page
loads in a headless browser without console errors; bad input is refused
with exit code 2 and nothing written. The Pareto and order helpers are
unit-tested on synthetic tables.

A third tiny sweep, the 2D falling patch (R1, R2 and CFS1 at dx = 0.5 and
0.25 m to 0.1 s full scale, drop height 2 m so that dx = 0.5 m is allowed),
checks the falling_patch_2d sections (docs/METHOD.md §8.2).
"""
from __future__ import annotations

import os
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import urlparse

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from sphimpact.cases import get_case
from sphimpact.cli import cli
from sphimpact.report import cheapest_meeting, observed_order, pareto_front
from sphimpact.workflow.campaign import expand
from sphimpact.workflow.sweep import sweep

REPO = Path(__file__).resolve().parents[2]

TINY = {
    "campaign": {"name": "tiny", "base": "gas_column_1d"},
    "defaults": {"numerics.dx": 0.5, "numerics.t_end": 0.8, "output.snapshot_every": 0.4},
    "case": [{"name": "R1", "set": {"phases.gas.rho0": 1.0}},
             {"name": "R2", "set": {"phases.gas.rho0": 4.0}}],
    "scaling": {"ratio": 40, "laws": ["pfs", "cfs"], "names": {"pfs": "PFS{index}",
                                                               "cfs": "CFS{index}"}},
}
CONV = {
    "campaign": {"name": "conv", "base": "gas_column_1d"},
    "defaults": {"numerics.t_end": 0.8, "output.snapshot_every": 0.4},
    "case": [{"name": "R1"}],
    "axis": [{"key": "numerics.dx", "label": "dx", "values": [0.5, 0.25]}],
}


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweeps")
    dirs = []
    for doc in (TINY, CONV):
        out = root / doc["campaign"]["name"]
        sweep(expand(doc), out, progress=False)
        dirs.append(out)
    return dirs


def run_report(*args):
    result = CliRunner().invoke(cli, ["report", *map(str, args)])
    assert result.exit_code == 0, (result.output, result.exception)
    return result


@pytest.fixture(scope="module")
def built(sweeps, tmp_path_factory):
    out = tmp_path_factory.mktemp("reports") / "both"
    run_report(*sweeps, "--out", out)
    return out


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs = []
        self.tags = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        for k, v in attrs:
            if k in ("src", "href") and v is not None:
                self.refs.append(v)


def page_refs(out: Path):
    parser = _Refs()
    parser.feed((out / "index.html").read_text(encoding="utf-8"))
    return parser


def csv_bytes(out: Path) -> dict:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*.csv"))}


# -- the page ------------------------------------------------------------------

def test_every_referenced_file_exists_and_links_are_relative(built):
    parser = page_refs(built)
    files = [r for r in parser.refs if not r.startswith("#")]
    assert any(r.endswith(".png") for r in files) and any(r.endswith(".csv") for r in files)
    for ref in files:
        url = urlparse(ref)
        assert not url.scheme and not url.netloc and not ref.startswith("/"), ref
        assert (built / url.path).is_file(), f"index.html references missing {ref}"
    anchors = [r[1:] for r in parser.refs if r.startswith("#")]
    html_text = (built / "index.html").read_text(encoding="utf-8")
    for a in anchors:
        assert f'id="{a}"' in html_text
    assert "script" not in parser.tags
    # no raw netCDF copied, nothing left over from the atomic build
    assert not list(built.rglob("*.nc"))
    assert not [p for p in built.parent.iterdir() if p.name.startswith(".")]
    # the sections that these sweeps call for
    for fig in ("tiny/froude_R1.png", "tiny/froude_R2.png", "tiny/impact_number.png",
                "conv/convergence_1.png", "conv/convergence_error.png", "conv/cost_1.png"):
        assert fig in files, fig
    for table in ("tiny/cases.csv", "tiny/froude_peaks.csv", "conv/cases.csv",
                  "conv/convergence.csv", "conv/pareto_front.csv"):
        assert table in files, table
    assert sum(p.stat().st_size for p in built.rglob("*") if p.is_file()) < 2_000_000


def test_csv_tables_identical_on_rebuild(built, sweeps):
    before = csv_bytes(built)
    page = (built / "index.html").read_bytes()
    pngs = {p.name: p.read_bytes() for p in built.rglob("*.png")}
    run_report(*sweeps, "--out", built)         # replaces the older report
    assert csv_bytes(built) == before
    assert (built / "index.html").read_bytes() == page
    # PNGs carry no date/software metadata: identical too with the same matplotlib
    assert {p.name: p.read_bytes() for p in built.rglob("*.png")} == pngs
    assert not [p for p in built.parent.iterdir() if p.name.startswith(".")]


def test_cases_table_follows_the_index(built, sweeps):
    index = pd.read_csv(sweeps[0] / "index.csv")
    cases = pd.read_csv(built / "tiny" / "cases.csv")
    assert list(cases["case"]) == ["R1", "PFS1", "CFS1", "R2", "PFS2", "CFS2"]
    assert list(cases["law"]) == ["none", "pfs", "cfs"] * 2
    assert (cases["status"] == "complete").all()
    idx = index.set_index("case").loc[cases["case"]]
    np.testing.assert_allclose(cases["peak_error"], idx["peak"] / idx["ref_peak"] - 1.0,
                               rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(cases["abs_peak_error"], np.abs(idx["peak_error"]), rtol=1e-5)
    for col, icol in (("S", "impact_number"), ("peak", "peak"), ("t_peak_s", "t_peak"),
                      ("ref_peak", "ref_peak"), ("wall_time_s", "wall_time_s")):
        np.testing.assert_allclose(cases[col], idx[icol], rtol=1e-5, err_msg=col)
    for col in ("n_steps", "n_particles", "n_pairs"):
        assert list(cases[col]) == list(idx[col]), col
    # model-scale cases: actual dx, and the full-scale peak is lambda times the gauge peak
    assert list(cases["dx_m"]) == pytest.approx([0.5, 0.5 / 40, 0.5 / 40] * 2)
    np.testing.assert_allclose(cases["peak_fs_Pa"],
                               idx["peak"] * idx["p0"] / idx["scale"], rtol=1e-5)
    # convergence: order from the two resolutions
    conv = pd.read_csv(built / "conv" / "convergence.csv")
    assert list(conv["dx_m"]) == [0.5, 0.25]
    e = np.abs(conv["peak_error"].to_numpy())
    assert conv["observed_order"].iloc[0] == pytest.approx(np.log(e[0] / e[1]) / np.log(2), rel=1e-4)


def test_page_opens_in_headless_browser(built):
    from sphimpact.report.screenshot import find_browser
    browser = find_browser()
    if browser is None:
        pytest.skip("chromium is not installed (apt-get install chromium)")
    proc = subprocess.run(
        [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--enable-logging=stderr", "--v=0", "--dump-dom", (built / "index.html").as_uri()],
        capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "<h1>sphimpact report" in proc.stdout
    # any message of the page on the console (the page has no scripts), e.g.
    # '...:INFO:CONSOLE:1] "Uncaught ReferenceError: ..."' or 'ERROR:CONSOLE'
    bad = [ln for ln in proc.stderr.splitlines() if "Uncaught" in ln or ":CONSOLE" in ln
           or "CONSOLE(" in ln or "Not allowed to load" in ln]
    assert not bad, bad


# -- bad input -------------------------------------------------------------------

def test_not_a_sweep_directory_exit_2_nothing_written(tmp_path, sweeps):
    bad = tmp_path / "not_a_sweep"
    bad.mkdir()
    (bad / "README").write_text("x")
    out = tmp_path / "reports" / "r"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.run([sys.executable, "-m", "sphimpact", "report", str(sweeps[1]), str(bad),
                           "--out", str(out)], capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and str(bad) in lines[0], proc.stderr
    assert "index.csv" in lines[0]
    assert not (tmp_path / "reports").exists()
    proc = subprocess.run([sys.executable, "-m", "sphimpact", "report", str(tmp_path / "missing"),
                           "--out", str(out)], capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 2 and "missing" in proc.stderr
    assert not (tmp_path / "reports").exists()


def test_refuses_to_replace_a_directory_that_is_not_a_report(tmp_path, sweeps):
    out = tmp_path / "data"
    out.mkdir()
    (out / "precious.txt").write_text("keep")
    result = CliRunner().invoke(cli, ["report", str(sweeps[1]), "--out", str(out)])
    assert result.exit_code == 2
    assert (out / "precious.txt").read_text() == "keep"


def test_unknown_scene_kind_gets_a_note(tmp_path, sweeps, monkeypatch):
    monkeypatch.setattr(get_case("gas_column_1d"), "report_sections", ())
    out = tmp_path / "r"
    run_report(sweeps[1], "--out", out)
    page = (out / "index.html").read_text(encoding="utf-8")
    assert "no report section for this kind yet" in page and "gas_column_1d" in page
    assert (out / "r" / "cases.csv").is_file()


# -- helpers ---------------------------------------------------------------------

def test_pareto_front_on_a_synthetic_table():
    t = pd.DataFrame({
        "case": ["a", "b", "c", "d", "e", "f", "g"],
        "wall_time_s": [1.0, 2.0, 2.0, 4.0, 8.0, 3.0, np.nan],
        "abs_peak_error": [0.10, 0.05, 0.07, 0.01, 0.01, 0.05, 0.0],
    })
    # a: fastest; b: better than a; c dominated by b; d: most accurate first;
    # e: dominated by d (same error, slower); f: dominated by b; g: no timing
    front = pareto_front(t["wall_time_s"], t["abs_peak_error"])
    assert list(t["case"][front]) == ["a", "b", "d"]
    # identical points are both on the front
    assert list(pareto_front([1.0, 1.0], [0.1, 0.1])) == [True, True]
    # errors equal to 4 digits are a tie, resolved by cost (unless rtol=0)
    assert list(pareto_front([1.0, 2.0], [0.1, 0.1 * (1 - 1e-6)])) == [True, False]
    assert list(pareto_front([1.0, 2.0], [0.1, 0.1 * (1 - 1e-6)], rtol=0.0)) == [True, True]
    assert cheapest_meeting(t, 0.05)["case"] == "b"
    assert cheapest_meeting(t, 0.01)["case"] == "d"
    assert cheapest_meeting(t, 0.001) is None


def test_finest_run_of_a_cost_group():
    """The reference of a cost group: the finest effective spacing (a refinement
    box counts), a uniform lattice before a graded one at the same spacing, then
    the smallest CFL number."""
    from types import SimpleNamespace

    from sphimpact.report.cost import effective_dx, finest_run

    def run(pos, dx, cfl, box=None):
        data = {"numerics": {"dx": dx, "cfl": cfl}}
        if box:
            data["refine"] = {"dx": [box]}
        get = {"numerics.dx": dx, "numerics.cfl": cfl}.__getitem__
        return SimpleNamespace(dx=dx, row={"_pos": pos},
                               scene=SimpleNamespace(data=data, get=get))

    uniform = [run(0, 0.25, 0.6), run(1, 0.125, 0.8), run(2, 0.125, 0.6), run(3, 0.125, 0.6)]
    assert finest_run(uniform) is uniform[2]                 # smallest CFL, first of equals
    graded = run(4, 0.25, 0.6, box=0.125)
    assert effective_dx(graded) == 0.125
    assert finest_run(uniform + [graded]) is uniform[2]      # uniform before graded
    finer = run(5, 0.25, 0.85, box=0.0625)
    assert finest_run(uniform + [graded, finer]) is finer


def test_observed_order():
    dx = np.array([0.5, 0.25, 0.125])
    assert observed_order(dx, 3.0 * dx**2) == pytest.approx(2.0)
    assert observed_order(dx, -0.1 * dx) == pytest.approx(1.0)
    assert np.isnan(observed_order([0.5], [0.1]))


# -- 2D falling patch (docs/METHOD.md §8.2, paper Table 2) ----------------------------

# R1 (light gas), R2 (heavy gas) and R1 at 1:40 under complete Froude scaling,
# each at dx = 0.5 and 0.25 m (600 and 2,400 particles in the half tank), to
# 0.1 s full scale: the patch is still falling (touch-down at 0.64 s from the
# 2 m drop used here, 2 m so that dx = 0.5 m resolves the gap with 4 particles).
# Partial Froude scaling is left out: at the same sound speeds and 1/40 of the
# lengths it takes ~6x the steps. Runtime: ~25-35 s for the six runs on one
# core (~2 s each at dx = 0.5, ~10 s at dx = 0.25), plus the one-off numba
# compile (~50 s) when the cache is cold; each report build takes a few s.
PATCH = {
    "campaign": {"name": "patch", "base": "falling_patch_2d"},
    "defaults": {"numerics.t_end": 0.1, "output.snapshot_every": 0.05,
                 "geometry.drop_height": 2.0},
    "case": [{"name": "R1", "set": {"phases.gas.rho0": 1.2}},
             {"name": "R2", "set": {"phases.gas.rho0": 4.0}}],
    "axis": [{"key": "numerics.dx", "label": "dx", "values": [0.5, 0.25]}],
    "scaling": {"ratio": 40, "laws": ["cfs"], "cases": ["R1"], "names": {"cfs": "CFS{index}"}},
}
PATCH_SECTIONS = ("Bottom pressure at full scale (paper Figs 8-9)",
                  "Interface velocity on the centre line (paper Fig. 7)",
                  "Particles (paper Fig. 10)",
                  "Pressure and velocity fields (paper Figs 8 and 13)",
                  "Filling ratio and conservation",
                  "Convergence of the bottom-centre peak",
                  "Cost of accuracy: differences from the finest run against wall time")


def sweep_and_report(doc, tmp_path_factory):
    """A 2D sweep of the campaign ``doc`` and its report: (sweep dir, report dir)."""
    import numba
    name = doc["campaign"]["name"]
    root = tmp_path_factory.mktemp(name)
    sw = root / name
    # one thread: at dx = 0.25 m the pair loops are threaded (> threads.MIN_PAIRS
    # pairs), and on a busy machine two threads were ~20x slower than one
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        sweep(expand(doc), sw, progress=False)
    finally:
        numba.set_num_threads(threads)
    out = root / "reports" / name
    run_report(sw, "--out", out)
    return sw, out


@pytest.fixture(scope="module")
def patch_report(tmp_path_factory):
    """The 2D sweep (see PATCH for its runtime) and its report."""
    return sweep_and_report(PATCH, tmp_path_factory)


def test_falling_patch_sections_files_and_rebuild(patch_report):
    sw, out = patch_report
    page = (out / "index.html").read_text(encoding="utf-8")
    for title in PATCH_SECTIONS:
        assert title in page, title
    assert "no report section for this kind yet" not in page
    files = [r for r in page_refs(out).refs if not r.startswith("#")]
    for ref in files:
        assert (out / urlparse(ref).path).is_file(), f"index.html references missing {ref}"
    for name in ("patch_pressure.csv", "patch_velocity.csv", "patch_r1_r2.csv",
                 "patch_snapshots.csv", "patch_filling.csv", "patch_convergence.csv",
                 "patch_velocity.png", "patch_filling.png", "patch_convergence_1.png",
                 "patch_particles_R1_dx0.25.png", "patch_fields_R1_dx0.25.png",
                 "patch_fields_R2_dx0.5.png", "cost_finest.csv", "cost_finest_1.png"):
        assert f"patch/{name}" in files, name
    assert sum(p.stat().st_size for p in out.rglob("*") if p.is_file()) < 2_000_000
    before = csv_bytes(out)
    run_report(sw, "--out", out)
    assert csv_bytes(out) == before


def test_falling_patch_tables_physics(patch_report):
    sw, out = patch_report
    t = out / "patch"
    g, drop = 9.81, 2.0
    t_ff = np.sqrt(2 * drop / g)
    pr = pd.read_csv(t / "patch_pressure.csv").set_index("case")
    # complete Froude scaling: CFS1 is R1 after scaling back (docs/METHOD.md §4)
    for dx in ("0.5", "0.25"):
        r1, cfs = pr.loc[f"R1_dx{dx}"], pr.loc[f"CFS1_dx{dx}"]
        assert cfs["ratio"] == 40 and r1["ratio"] == 1
        assert cfs["peak_fs_Pa"] == pytest.approx(r1["peak_fs_Pa"], rel=1e-6)
        assert cfs["t_peak_fs_s"] == pytest.approx(r1["t_peak_fs_s"], rel=1e-6)
        assert cfs["peak_over_scale1"] == pytest.approx(1.0, rel=1e-6)
    # free-fall touch-down at full scale, whatever the run's scale
    np.testing.assert_allclose(pr["t_free_fall_fs_s"], t_ff, rtol=1e-6)
    np.testing.assert_allclose(pr["touch_down_speed_fs_m_s"], g * t_ff, rtol=1e-6)
    vel = pd.read_csv(t / "patch_velocity.csv").set_index("case")
    # the runs end before 0.4 s: no value there; at their end the free-fall line is -g t
    assert vel["v_04_fs_m_s"].isna().all()
    np.testing.assert_allclose(vel["t_end_fs_s"], 0.1, rtol=1e-6)
    np.testing.assert_allclose(vel["free_fall_end_fs_m_s"], -g * 0.1, rtol=1e-6)
    np.testing.assert_allclose(vel["v_touch_down_fs_m_s"], -g * t_ff, rtol=1e-6)
    # still (nearly) in free fall: the gas barely slows the patch yet
    np.testing.assert_allclose(vel["v_end_fs_m_s"], -g * 0.1, rtol=0.05)
    # and CFS1 moves as R1 after scaling (velocities x sqrt(lambda))
    for dx in ("0.5", "0.25"):
        assert vel.loc[f"CFS1_dx{dx}", "v_end_fs_m_s"] == pytest.approx(
            vel.loc[f"R1_dx{dx}", "v_end_fs_m_s"], rel=1e-6)
    pair = pd.read_csv(t / "patch_r1_r2.csv")
    assert len(pair) == 2 and np.isfinite(pair["dv_R2_minus_R1_m_s"]).all()
    fill = pd.read_csv(t / "patch_filling.csv")
    assert (fill["mass_error"] < 1e-9).all()
    assert ((fill["filling_min"] > 0.5) & (fill["filling_min"] < 1.2)).all()
    snaps = pd.read_csv(t / "patch_snapshots.csv")
    assert set(snaps["case"]) == {"R1_dx0.5", "R1_dx0.25", "R2_dx0.5", "R2_dx0.25"}
    conv = pd.read_csv(t / "patch_convergence.csv")
    assert sorted(set(conv["case"].str.split("_").str[0])) == ["CFS1", "R1", "R2"]
    for _, grp in conv.groupby("group"):
        assert list(grp["dx_fs_m"]) == [0.5, 0.25]
        assert grp["peak_vs_finest"].iloc[-1] == 0.0
    np.testing.assert_allclose(conv.set_index("case").loc[pr.index, "peak_fs_Pa"],
                               pr["peak_fs_Pa"], rtol=1e-5)
    # the impulse and rise time of a scale-1 run are the run summary's (the same
    # trace, analysis.pulse_impulse / rise_time; 1e-5: the report's CSV keeps 6
    # significant digits, as for the peaks above)
    summary = pd.read_csv(sw / "index.csv").set_index("case")
    for case in ("R1_dx0.5", "R1_dx0.25", "R2_dx0.5", "R2_dx0.25"):
        rec = conv.set_index("case").loc[case]
        assert rec["impulse_fs_Pa_s"] == pytest.approx(summary.loc[case, "impulse"], rel=1e-5)
        assert rec["rise_time_fs_s"] == pytest.approx(summary.loc[case, "rise_time"], rel=1e-5)
    # cost of accuracy: one group per case and law, the dx 0.25 run its reference
    # (zero differences), the dx 0.5 run's differences recomputed from the index
    cost = pd.read_csv(t / "cost_finest.csv")
    index = pd.read_csv(sw / "index.csv").set_index("case")
    assert len(cost) == 6 and cost.groupby("group").size().eq(2).all()
    ref = cost[cost["reference"]]
    assert sorted(ref["case"]) == ["CFS1_dx0.25", "R1_dx0.25", "R2_dx0.25"]
    assert (ref[["diff_peak_gauge_Pa", "diff_impulse", "diff_rise_time"]] == 0).all().all()
    for rec in cost[~cost["reference"]].to_dict("records"):
        fine = index.loc[rec["case"].replace("dx0.5", "dx0.25")]
        coarse = index.loc[rec["case"]]
        assert rec["diff_peak_gauge_Pa"] == pytest.approx(
            coarse["peak_gauge_Pa"] / fine["peak_gauge_Pa"] - 1, rel=1e-5, abs=1e-9)
        assert rec["diff_impulse"] == pytest.approx(
            coarse["impulse"] / fine["impulse"] - 1, rel=1e-5, abs=1e-9)
        assert rec["diff_rise_time"] == pytest.approx(
            (coarse["rise_time"] - fine["rise_time"]) / fine["pulse_width"], rel=1e-5, abs=1e-9)


# The breaking-wave impact (docs/METHOD.md §8.6), coarse: dx = 0.25 m with the
# crest 1 m from the wall (face_gap 2.5 m), 0.3 s full scale (closure at ~0.11 s,
# the first pocket maximum at ~0.2 s): air, heavy gas and air at 1:40 under
# complete Froude scaling (~30 s each on one core).
WAVE = {
    "campaign": {"name": "wave", "base": "wave_impact_2d"},
    "defaults": {"numerics.dx": 0.25, "geometry.face_gap": 2.5, "numerics.t_end": 0.3,
                 "output.snapshot_every": 0.05},
    "case": [{"name": "air", "set": {"phases.gas.rho0": 1.2}},
             {"name": "heavy", "set": {"phases.gas.rho0": 4.0}},
             # campaigns/wave_panel.toml's soft panel in the wall of "air" (~40 s more)
             {"name": "soft", "set": {"phases.gas.rho0": 1.2, "panel.wall": "wall",
                                      "panel.bottom": 1.5, "panel.top": 4.5,
                                      "panel.thickness": 0.2, "panel.youngs_modulus": 1.0e9,
                                      "panel.density": 500.0, "panel.modes": 4}}],
    "scaling": {"ratio": 40, "laws": ["cfs"], "cases": ["air"], "names": {"cfs": "CFS_{name}"}},
}
WAVE_SECTIONS = [title for title, _ in get_case("wave_impact_2d").report_sections
                 if title != "Resolution"]     # (one dx here)


@pytest.fixture(scope="module")
def wave_report(tmp_path_factory):
    return sweep_and_report(WAVE, tmp_path_factory)


def test_wave_impact_sections_and_scaling(wave_report):
    sw, out = wave_report
    page = (out / "index.html").read_text(encoding="utf-8")
    for title in WAVE_SECTIONS:
        assert title in page, title
    files = [r for r in page_refs(out).refs if not r.startswith("#")]
    for ref in files:
        assert (out / urlparse(ref).path).is_file(), f"index.html references missing {ref}"
    t = out / "wave"
    summ = pd.read_csv(t / "wave_summary.csv").set_index("case")
    assert set(summ.index) == {"air", "heavy", "soft", "CFS_air"}
    assert np.isfinite(summ["closure_fs_s"]).all()
    assert (summ["pocket_peak_fs_Pa"] > 0).all() and (summ["impulse_fs_Ns_m"] > 0).all()
    # CFS is scale 1 in other units: the same traces and figures at full scale
    sc = pd.read_csv(t / "wave_scaling.csv").set_index("case")
    row = sc.loc["CFS_air"]
    assert row["pocket_trace_diff"] < 1e-6 and row["wall_trace_diff"] < 1e-6
    for k in ("peak_ratio", "impulse_ratio", "wall_peak_ratio", "model_peak_ratio"):
        assert row[k] == pytest.approx(1.0, rel=1e-6), k
    for k in ("closure_fs_s", "pocket_peak_fs_Pa", "impulse_fs_Ns_m"):
        assert summ.loc["CFS_air", k] == pytest.approx(summ.loc["air", k], rel=1e-6), k
    wall = pd.read_csv(t / "wave_wall_maxima.csv")
    assert wall.groupby("case").size().to_dict() == {"air": 25, "heavy": 25, "soft": 25,
                                                     "CFS_air": 25}
    np.testing.assert_allclose(wall[wall.case == "CFS_air"]["p_max_fs_Pa"].values,
                               wall[wall.case == "air"]["p_max_fs_Pa"].values, rtol=1e-6)
    assert "wave/wave_fields_air.png" in files and "wave/wave_fields_heavy.png" in files
    # conservation (report/health.py): mass to round-off, the gas counted with its pocket
    # (relabelled at closure: the gas alone loses what the pocket gains); the fluid (+ the
    # soft panel's work) energy falls from start to end (the Riemann fluxes dissipate)
    health = pd.read_csv(t / "health.csv").set_index("case")
    assert set(health.index) == {"air", "heavy", "soft", "CFS_air"}
    assert (health["mass_error"] < 1e-12).all() and (health["phase_mass_error"] < 1e-12).all()
    assert (health["energy_change"] < 0.0).all() and (health["energy_rises"] >= 0).all()


def test_wave_panel_section_compares_with_the_rigid_run(wave_report):
    """The hydro-elastic section: the panel run against the rigid run of its dx
    (the ratios of the two runs' own summary figures), the trapped gas at its
    most compressed below its area at closure, the panel pushed out of the fluid
    by a positive net load; no convergence table from one resolution."""
    from sphimpact.io.store import read_run
    sw, out = wave_report
    t = out / "wave"
    panel = pd.read_csv(t / "wave_panel_summary.csv").set_index("case")
    summ = pd.read_csv(t / "wave_summary.csv").set_index("case")
    assert set(panel.index) == {"air", "soft"}      # (not "heavy": another gas)
    # the CSVs keep 6 significant digits (rounding <= 5e-6 relative per figure): the
    # ratio of two rounded figures minus 1 agrees with the section's to < 1e-5
    for col, vs in (("pocket_peak_fs_Pa", "peak_vs_rigid"), ("impulse_fs_Ns_m", "impulse_vs_rigid"),
                    ("pocket_impulse_fs_Pa_s", "pocket_impulse_vs_rigid")):
        assert panel.loc["soft", vs] == pytest.approx(
            summ.loc["soft", col] / summ.loc["air", col] - 1, abs=1e-5), vs
        assert panel.loc["soft", col] == pytest.approx(summ.loc["soft", col], rel=1e-6)
    index = pd.read_csv(sw / "index.csv").set_index("case")
    for case in ("air", "soft"):
        ds = read_run(sw / index.loc[case, "file"], load=False)
        try:
            area = np.asarray(ds["pocket_area"].values, dtype=float)
        finally:
            ds.close()
        closed = area[np.isfinite(area)]
        a_min = panel.loc[case, "pocket_area_min_fs_m2"]     # (scale 1: full scale)
        assert 0.0 < a_min < closed[0], case
        assert np.min(np.abs(closed / a_min - 1)) < 5e-6      # one of the recorded areas
    assert panel.loc["soft", "area_vs_rigid"] == pytest.approx(
        panel.loc["soft", "pocket_area_min_fs_m2"] / panel.loc["air", "pocket_area_min_fs_m2"] - 1,
        abs=1e-5)
    assert panel.loc["soft", "panel_w_max_fs_m"] < 0.0          # pushed out of the fluid
    assert panel.loc["soft", "panel_impulse_fs_Ns_m"] > 0.0
    assert not (t / "wave_panel_convergence.csv").exists()


def test_panel_convergence_steps_from_the_coarsest():
    """panel_convergence: per wall treatment and stiffness, the differences
    from coarse to fine and their steps in percentage points; model-scale
    rows and rigid rows left out."""
    from sphimpact.report.wave_panel import panel_convergence
    rows = []
    for walls, E, dx, peak in (("MUSCL", 1e9, 0.1, -0.25), ("MUSCL", 1e9, 0.25, -0.10),
                               ("MUSCL", 1e9, 0.08, -0.30), ("MUSCL", 1e10, 0.1, -0.01),
                               ("MUSCL", 1e10, 0.08, -0.05), ("first order", 1e9, 0.1, -0.2)):
        rows.append({"law": "none", "walls": walls, "E_fs_Pa": E, "dx_fs_m": dx,
                     "peak_vs_rigid": peak, "impulse_vs_rigid": peak / 2})
    rows.append({"law": "cfs", "walls": "MUSCL", "E_fs_Pa": 1e9, "dx_fs_m": 0.25,
                 "peak_vs_rigid": 0.5, "impulse_vs_rigid": 0.5})
    rows.append({"law": "none", "walls": "MUSCL", "E_fs_Pa": np.nan, "dx_fs_m": 0.1,
                 "peak_vs_rigid": np.nan, "impulse_vs_rigid": np.nan})
    conv = panel_convergence(pd.DataFrame(rows))
    soft = conv[(conv.walls == "MUSCL") & (conv.E_fs_Pa == 1e9)]
    assert soft["dx_fs_m"].tolist() == [0.25, 0.1, 0.08]
    np.testing.assert_allclose(soft["peak_step_pp"].values[1:], [-15.0, -5.0], rtol=1e-12)
    np.testing.assert_allclose(soft["impulse_step_pp"].values[1:], [-7.5, -2.5], rtol=1e-12)
    assert np.isnan(soft["peak_step_pp"].values[0])
    stiff = conv[(conv.walls == "MUSCL") & (conv.E_fs_Pa == 1e10)]
    assert stiff["peak_step_pp"].values[1] == pytest.approx(-4.0, rel=1e-12)
    assert len(conv) == 6 and "area_vs_rigid" not in conv.columns


def test_wall_treatment_label_names_the_first_order_phases():
    """The wave-panel section pairs a panel with the rigid run of its wall
    treatment: first order, MUSCL, or MUSCL with the phases that keep
    first-order wall pairs (phases.<name>.wall_muscl = false) — three labels."""
    from types import SimpleNamespace

    from sphimpact.config.scene import load_scene
    from sphimpact.report.wave_panel import _walls
    base = ["geometry.face_gap=2.5", "numerics.dx=0.25"]
    labels = []
    for extra in ([], ["numerics.wall_muscl=true"],
                  ["numerics.wall_muscl=true", "phases.gas.wall_muscl=false"]):
        sc = load_scene("wave_impact_2d", base + extra)
        run = SimpleNamespace(scene=sc, row={"effects": ",".join(sc.implied_effects())})
        labels.append(_walls(run))
    assert labels == ["first order", "MUSCL", "MUSCL (gas first order)"]


DAM = {
    "campaign": {"name": "dam", "base": "dam_break_2d"},
    "defaults": {"output.snapshot_every": 0.01},
    "case": [
        {"name": "col", "set": {"numerics.dx": 0.015, "numerics.t_end": 0.8}},
        {"name": "mm", "set": {"geometry.column_width": 0.05715, "geometry.column_height": 0.1143,
                               "geometry.tank_length": 0.9144, "geometry.tank_height": 0.2286,
                               "geometry.probe_height": 0.01143, "phases.liquid.c0": 21.0,
                               "numerics.dx": 0.005715, "numerics.t_end": 0.25,
                               "output.snapshot_every": 0.005}},
    ],
}
SPRING = {
    "campaign": {"name": "spring", "base": "gas_column_1d"},
    "defaults": {"numerics.t_end": 1.2, "numerics.dx": 0.25, "wall.name": "bottom",
                 "wall.mass": 100.0, "wall.stiffness": 1.0e6},
    "case": [{"name": "soft", "set": {}}, {"name": "damped", "set": {"wall.damping": 2000.0}}],
}


def test_dam_break_and_spring_wall_sections(tmp_path_factory):
    """The liquid-only and spring-wall report sections: their figures and
    tables exist, the front and the wall rise are compared with the published
    data, the spring runs with their model (coarse runs: the tests of
    tests/cases hold the accuracy)."""
    sw, out = sweep_and_report(DAM, tmp_path_factory)
    page = (out / "index.html").read_text(encoding="utf-8")
    assert "Surge front and far-wall pressure against the experiments" in page
    assert "Martin" in page and "Buchner" in page
    files = [r for r in page_refs(out).refs if not r.startswith("#")]
    for name in ("dam_break.png", "dam_break_fields.png", "dam_break_summary.csv"):
        assert f"report/{name}" in files or any(f.endswith(name) for f in files), name
    summ = pd.read_csv(next(out.rglob("dam_break_summary.csv"))).set_index("case")
    # within the bracket of tests/cases/test_free_surface.py (ahead of the experiments by
    # < 12 %: the converged model's front, docs/METHOD.md §8.7)
    assert summ.loc["mm", "front_points"] >= 6 and summ.loc["mm", "front_error_max"] < 0.12
    assert summ.loc["col", "wall_rise"] == pytest.approx(summ.loc["col", "buchner_wall_rise"],
                                                         rel=0.05)
    sw, out = sweep_and_report(SPRING, tmp_path_factory)
    page = (out / "index.html").read_text(encoding="utf-8")
    assert "Spring-mounted wall against the spring-wall piston model" in page
    summ = pd.read_csv(next(out.rglob("spring_wall_summary.csv"))).set_index("case")
    assert set(summ.index) == {"soft", "damped"}
    assert (summ["peak1_error"].abs() < 0.05).all()     # dx = 0.25 m: +2.7 %
    assert (summ["wall_balance"] < 1e-9).all()
