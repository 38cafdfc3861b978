"""`sphimpact sweep`: storing, resuming, crash safety, MPI, Froude similarity.

Real simulations of a tiny campaign (1D gas column, dx = 0.5 m, 0.3 s, three
density pairs and their CFS versions at 1:40: about 0.1 s a run once the
kernels are compiled). The first in-process sweep compiles the numba kernels
(or loads them from the on-disk cache) once per pytest process; the
subprocesses (CLI, SIGKILL, mpiexec) start after it and reuse that cache.
"""
from __future__ import annotations

import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

import sphimpact.engine.driver as sphimpact_engine
import sphimpact.workflow.sweep as sweep_mod
from sphimpact.workflow import analysis
from sphimpact.workflow.campaign import load_campaign
from sphimpact.cli import cli as sphimpact_cli
from sphimpact.errors import InputError, SimulationFailure
from sphimpact.io.store import is_complete, read_run
from sphimpact.workflow.sweep import run_path, sweep

REPO = Path(__file__).resolve().parents[2]
RUN_FILE = re.compile(r"^[0-9a-f]{16}\.nc$")
# cost columns differ between two computations of the same runs, and so does how they
# ran (one thread per rank under mpiexec, numba's count in a serial sweep): these 1D
# runs are below the pair count where threads are used, so their results do not
COST_COLUMNS = ["wall_time_s", "compile_time_s", "particle_steps_per_s", "threads", "mpi_ranks"]
SUBPROCESS_TIMEOUT = 600          # a subprocess may have to compile (~40 s) if the sources change

TINY = """\
[campaign]
name = "tiny"
description = "gas column, 30 particles, 0.3 s: R1-, R2- and R4-like pairs and CFS at 1:40"
base = "gas_column_1d"

[defaults]
"numerics.dx" = 0.5
"numerics.t_end" = 0.3
"output.snapshot_every" = 0.1

[[case]]
name = "A1"
set = { "phases.gas.rho0" = 1.0, "phases.liquid.rho0" = 1000.0 }
expect = { impact_number = "1.01" }

[[case]]
name = "A2"
set = { "phases.gas.rho0" = 4.0, "phases.liquid.rho0" = 1000.0 }
expect = { impact_number = "0.25" }

[[case]]
name = "A4"
set = { "phases.gas.rho0" = 2.0, "phases.liquid.rho0" = 500.0 }
expect = { impact_number = "0.25", density_ratio = "0.0040" }

[scaling]
ratio = 40
laws = ["cfs"]
"""
TINY_CASES = ["A1", "A2", "A4", "A1_cfs", "A2_cfs", "A4_cfs"]

# Several slightly longer runs (~0.5 s each): a sweep to kill in the middle.
LONGER = """\
[campaign]
name = "longer"
base = "gas_column_1d"

[defaults]
"numerics.dx" = 0.25
"numerics.t_end" = 0.8
"output.snapshot_every" = 0.1

[[case]]
name = "G1"
[[case]]
name = "G2"
set = { "phases.gas.rho0" = 2.0 }
[[case]]
name = "G4"
set = { "phases.gas.rho0" = 4.0 }
[[case]]
name = "G8"
set = { "phases.gas.rho0" = 8.0 }
[[case]]
name = "G16"
set = { "phases.gas.rho0" = 16.0 }
[[case]]
name = "G32"
set = { "phases.gas.rho0" = 32.0 }
"""

# Shock tube: the air pushed onto the right wall at 500 m/s makes its last
# particle leave the domain within a few steps -> SimulationFailure.
SHOCK = """\
[campaign]
name = "shock"
base = "shock_tube_1d"

[defaults]
"numerics.dx" = 0.02

[[case]]
name = "calm"
[[case]]
name = "receding"
set = { "right.u" = -500.0 }
[[case]]
name = "escape"
set = { "right.u" = 500.0 }
"""


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO)] + [p for p in [env.get("PYTHONPATH")] if p])
    env.pop("PYTHONSTARTUP", None)
    for k in sweep_mod.MPI_ENV:
        env.pop(k, None)
    return env


def cli(*args, cwd, launcher=()) -> subprocess.CompletedProcess:
    return subprocess.run([*launcher, sys.executable, "-m", "sphimpact", *args], cwd=cwd, env=_env(),
                          capture_output=True, text=True, timeout=SUBPROCESS_TIMEOUT)


def stamps(out: Path) -> dict:
    """{file name: (mtime_ns, inode)} of the run files: a rewrite changes both."""
    return {p.name: (p.stat().st_mtime_ns, p.stat().st_ino) for p in (out / "runs").iterdir()}


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    d = tmp_path_factory.mktemp("campaigns")
    path = write(d / "tiny.toml", TINY)
    return path, load_campaign(path)


@pytest.fixture(scope="module")
def serial(tiny, tmp_path_factory):
    """The tiny campaign swept in-process, serially (compiles the kernels once)."""
    path, camp = tiny
    out = tmp_path_factory.mktemp("serial")
    t0 = time.perf_counter()
    index = sweep(camp, out, progress=False)
    return out, index, time.perf_counter() - t0


def copy_sweep(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)          # copy2: the copies keep their mtimes
    return dst


# -- serial sweep, resume -------------------------------------------------------

def test_serial_sweep_writes_runs_and_index(tiny, serial):
    _, camp = tiny
    out, index, _ = serial
    assert list(index["case"]) == TINY_CASES
    assert (index["status"] == "complete").all(), index[["case", "status"]]
    names = {p.name for p in (out / "runs").iterdir()}
    assert names == {f"{r.run_id}.nc" for r in camp.runs}, "one file per run, no leftovers"
    for run, row in zip(camp.runs, index.itertuples()):
        path = run_path(out, run)
        assert is_complete(path)
        assert row.file == f"runs/{run.run_id}.nc" and row.run_id == run.run_id
        assert row.wall_time_s > 0 and row.compile_time_s >= 0
        assert row.threads >= 1 and row.mpi_ranks == 1      # recorded: how the run ran
        assert math.isfinite(row.peak) and row.peak > 0
        assert 0 < row.t_peak <= run.scene.get("numerics.t_end") * (1 + 1e-12)
        with read_run(path) as ds:
            assert ds.attrs["status"] == "complete"
            assert ds.attrs["scaling_law"] == run.law
            assert ds.attrs["scene"] == run.scene.to_toml()
    on_disk = pd.read_csv(out / "index.csv")
    assert list(on_disk["case"]) == TINY_CASES
    assert list(on_disk["status"]) == ["complete"] * 6
    for col in ("peak", "t_peak", "wall_time_s", "impact_number", "dx"):
        np.testing.assert_allclose(on_disk[col], index[col], rtol=1e-9)
    assert not list(out.glob(".*")), "no temporary files left in the sweep directory"


def test_second_sweep_computes_nothing(tiny, serial, monkeypatch):
    _, camp = tiny
    out, index, _ = serial
    before = stamps(out)

    def no_compute(out, run, comm=None, progress=None):
        raise AssertionError(f"{run.name} recomputed")

    monkeypatch.setattr(sweep_mod, "compute_run", no_compute)
    t0 = time.perf_counter()
    again = sweep(camp, out, progress=False)
    assert time.perf_counter() - t0 < 10
    assert stamps(out) == before
    pd.testing.assert_frame_equal(again, index)


def test_force_recomputes_every_run(tiny, serial, tmp_path):
    _, camp = tiny
    out = copy_sweep(serial[0], tmp_path / "forced")
    before = stamps(out)
    index = sweep(camp, out, force=True, progress=False)
    after = stamps(out)
    assert after.keys() == before.keys()
    assert all(after[k] != before[k] for k in before), "every run file rewritten"
    assert (index["status"] == "complete").all()
    # deterministic: the same numbers again
    pd.testing.assert_frame_equal(index.drop(columns=COST_COLUMNS),
                                  serial[1].drop(columns=COST_COLUMNS))


def test_truncated_run_is_recomputed_and_stale_files_removed(tiny, serial, tmp_path, monkeypatch):
    _, camp = tiny
    out = copy_sweep(serial[0], tmp_path / "damaged")
    victim = run_path(out, camp.runs[1])
    size = victim.stat().st_size
    with open(victim, "r+b") as fh:
        fh.truncate(size // 2)
    assert not is_complete(victim)
    assert sweep_mod.run_state(out, camp.runs[1]) == "pending"
    stale = [out / "runs" / f".{camp.runs[0].run_id}.nc.tmp-123",
             out / "runs" / ".xxx.tmp-123",
             out / "runs" / f".{camp.runs[2].run_id}.claim",
             out / ".index.csv.tmp-4242"]
    for f in stale:
        f.write_bytes(b"half a file")
    before = stamps(out)

    computed = []
    real = sweep_mod.compute_run
    monkeypatch.setattr(sweep_mod, "compute_run",
                        lambda o, run, comm=None, progress=None: computed.append(run.name) or real(o, run))
    index = sweep(camp, out, progress=False)
    assert computed == [camp.runs[1].name], "only the truncated run is recomputed"
    assert is_complete(victim) and victim.stat().st_size > size // 2
    assert not any(f.exists() for f in stale), [f.name for f in stale if f.exists()]
    after = stamps(out)
    assert set(after) == {f"{r.run_id}.nc" for r in camp.runs}
    for name, st in after.items():
        assert (st == before[name]) == (name != victim.name), name
    assert (index["status"] == "complete").all()
    pd.testing.assert_frame_equal(index.drop(columns=COST_COLUMNS),
                                  serial[1].drop(columns=COST_COLUMNS))


def test_only_runs_the_named_cases(tiny, serial, tmp_path):
    path, camp = tiny
    out = tmp_path / "only"
    index = sweep(camp, out, progress=False, only=["A1", "A4*"]).set_index("case")
    done = sorted(index.index[index["status"] == "complete"])
    assert done == ["A1", "A4", "A4_cfs"]
    assert sorted(index.index[index["status"] == "pending"]) == ["A1_cfs", "A2", "A2_cfs"]
    assert len(list((out / "runs").glob("*.nc"))) == 3
    with pytest.raises(InputError, match="--only"):
        sweep(camp, out, progress=False, only=["B7"])
    proc = cli("sweep", str(path), "--out", str(out), "--only", "B7", cwd=tmp_path)
    assert proc.returncode == 2 and "--only" in proc.stderr and "A1, A2" in proc.stderr


def test_dry_run_shows_the_state_of_an_existing_sweep(tiny, serial, tmp_path):
    path, camp = tiny
    out = copy_sweep(serial[0], tmp_path / "partial")
    run_path(out, camp.runs[4]).unlink()
    before = stamps(out)
    res = CliRunner().invoke(sphimpact_cli, ["sweep", str(path), "--out", str(out), "--dry-run"])
    assert res.exit_code == 0, res.output
    rows = [ln.split() for ln in res.output.strip().splitlines()[1:]]
    assert [r[0] for r in rows] == TINY_CASES
    assert [r[-1] for r in rows] == ["complete"] * 4 + ["pending", "complete"]
    assert stamps(out) == before


# -- crash safety -----------------------------------------------------------------

def test_sigkill_mid_sweep_leaves_no_corrupt_run_and_resumes(serial, tmp_path):
    campaign = write(tmp_path / "longer.toml", LONGER)
    camp = load_campaign(campaign)
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "sphimpact", "sweep", str(campaign),
                             "--out", str(out), "-q"], cwd=tmp_path, env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + SUBPROCESS_TIMEOUT
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            runs = out / "runs"
            if runs.is_dir() and any(RUN_FILE.match(p.name) for p in runs.iterdir()):
                break
            time.sleep(0.01)
        assert proc.poll() is None, f"the sweep ended before it could be killed: {proc.stderr.read()}"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL

    files = sorted((out / "runs").iterdir())
    finished = {p.name: p for p in files if RUN_FILE.match(p.name)}
    assert finished, "the first run file had appeared"
    for name, p in finished.items():
        assert is_complete(p), f"{name} looks finished but is not complete"
    assert len(finished) < len(camp.runs), "the kill must land mid-sweep"
    print(f"killed with {len(finished)}/{len(camp.runs)} runs finished; "
          f"other files: {[p.name for p in files if p.name not in finished]}")
    assert not (out / "index.csv").exists()
    before = stamps(out)

    index = sweep(camp, out, progress=False)
    assert sorted(index["case"]) == sorted(r.name for r in camp.runs)
    assert index["case"].is_unique and len(index) == len(camp.runs)
    assert (index["status"] == "complete").all()
    assert all(is_complete(run_path(out, r)) for r in camp.runs)
    after = stamps(out)
    assert set(after) == {f"{r.run_id}.nc" for r in camp.runs}, "stale temporaries removed"
    for name in finished:
        assert after[name] == before[name], f"{name} finished before the kill and was recomputed"
    on_disk = pd.read_csv(out / "index.csv")
    assert on_disk["case"].value_counts().to_dict() == {r.name: 1 for r in camp.runs}


# -- MPI --------------------------------------------------------------------------

def test_mpi_sweep_equals_serial(tiny, serial, mpiexec, tmp_path):
    path, camp = tiny
    out = tmp_path / "mpi"
    proc = cli("sweep", str(path), "--out", str(out), "-q", cwd=tmp_path, launcher=(mpiexec, "-n", "2"))
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    # each run computed once, by one rank
    done = re.findall(r"rank (\d+): (\S+) (\w+) \(", proc.stderr)   # (not anchored: robust to interleaving)
    assert sorted(c for _, c, _ in done) == sorted(TINY_CASES), proc.stderr
    assert all(status == "complete" for _, _, status in done)
    assert {int(r) for r, _, _ in done} <= {0, 1}
    assert proc.stdout.count("tiny: 6 runs") == 1, "one summary line, from rank 0"

    serial_out = serial[0]
    for run in camp.runs:
        with read_run(run_path(serial_out, run)) as a, read_run(run_path(out, run)) as b:
            assert np.array_equal(a["probe_pressure"].values, b["probe_pressure"].values), run.name
            assert np.array_equal(a["time"].values, b["time"].values), run.name
            assert np.array_equal(a["p"].values, b["p"].values), run.name
    assert {p.name for p in (out / "runs").iterdir()} == {f"{r.run_id}.nc" for r in camp.runs}, \
        "no claims or temporaries left"
    b = pd.read_csv(out / "index.csv")
    assert (b["threads"] == 1).all() and (b["mpi_ranks"] == 1).all()   # one thread per rank
    a = pd.read_csv(serial_out / "index.csv").drop(columns=COST_COLUMNS)
    b = b.drop(columns=COST_COLUMNS)
    pd.testing.assert_frame_equal(a, b)


def test_mpi_sweep_with_ranks_per_run_decomposes_each_run(tiny, serial, mpiexec, tmp_path):
    """--ranks-per-run 2 on 2 ranks: one group computes every run, each run
    decomposed over both ranks; equal to the serial runs up to summation
    order (tolerances as in test_decomposition.py)."""
    path, camp = tiny
    out = tmp_path / "rpr"
    proc = cli("sweep", str(path), "--out", str(out), "-q", "--ranks-per-run", "2", cwd=tmp_path,
               launcher=(mpiexec, "-n", "2"))
    assert proc.returncode == 0, proc.stderr
    done = re.findall(r"^ranks 0-1: (\S+) (\w+) \(", proc.stderr, flags=re.M)
    assert sorted(c for c, _ in done) == sorted(TINY_CASES), proc.stderr
    assert all(status == "complete" for _, status in done)
    serial_out = serial[0]
    for run in camp.runs:
        with read_run(run_path(serial_out, run)) as a, read_run(run_path(out, run)) as b:
            assert int(b.attrs["mpi_ranks"]) == 2
            assert a.sizes["time"] == b.sizes["time"], run.name
            ref = a["probe_pressure"].values
            assert np.abs(b["probe_pressure"].values - ref).max() < 1e-11 * np.abs(ref).max()
    assert {p.name for p in (out / "runs").iterdir()} == {f"{r.run_id}.nc" for r in camp.runs}


def test_mpi_sweep_with_bad_out_stops_every_rank(tiny, mpiexec, tmp_path):
    path, _ = tiny
    blocker = write(tmp_path / "a_file", "x")
    t0 = time.perf_counter()
    proc = subprocess.run([mpiexec, "-n", "2", sys.executable, "-m", "sphimpact", "sweep", str(path),
                           "--out", str(blocker / "sub"), "-q"], cwd=tmp_path, env=_env(),
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "--out" in proc.stderr and "Traceback" not in proc.stderr
    assert time.perf_counter() - t0 < 60
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


# -- Froude similarity --------------------------------------------------------------

def _trace(out, run):
    with read_run(run_path(out, run)) as ds:
        return (ds["time"].values, ds["probe_pressure"].values[0], float(ds.attrs["p0"]),
                float(ds.attrs["scale"]), analysis.scene_of(ds))


def _rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_cfs_run_matches_scale_1_after_froude_scaling(tiny, serial):
    """Acceptance of the campaigns issue: complete Froude scaling is exact."""
    _, camp = tiny
    out = serial[0]
    runs = {r.name: r for r in camp.runs}
    errors = {}
    for case in ("A1", "A2", "A4"):
        t1, p1, p0_1, scale1, sc1 = _trace(out, runs[case])
        tm, pm, p0_m, scale_m, scm = _trace(out, runs[f"{case}_cfs"])
        assert scale1 == 1.0 and scale_m == pytest.approx(1 / 40, rel=1e-15)
        rho_l = sc1.get("phases.liquid.rho0")
        assert scm.get("phases.liquid.rho0") == rho_l
        t_fs, gauge_fs = analysis.full_scale(tm, pm, p0_m, scale_m, rho_l, rho_l)
        errors[case] = (_rel(t_fs, t1), _rel(gauge_fs, p1 - p0_1))
        assert errors[case][0] < 1e-6 and errors[case][1] < 1e-6, (case, errors[case])
    print("CFS similarity (time, gauge pressure) relative errors:", errors)
    index = serial[1].set_index("case")
    for case in ("A1", "A2", "A4"):
        assert index.loc[f"{case}_cfs", "peak"] == pytest.approx(index.loc[case, "peak"], rel=1e-6)
        assert index.loc[f"{case}_cfs", "t_peak"] * math.sqrt(40) == pytest.approx(
            index.loc[case, "t_peak"], rel=1e-6)


def test_same_impact_number_pair_matches_per_liquid_density(tiny, serial):
    """R2/R4-like: gas 4 / liquid 1000 vs 2 / 500, same S: the gauge pressure
    divided by the liquid density is the same trace."""
    _, camp = tiny
    out = serial[0]
    runs = {r.name: r for r in camp.runs}
    for a, b in (("A2", "A4"), ("A2_cfs", "A4_cfs")):
        ta, pa, p0a, _, sa = _trace(out, runs[a])
        tb, pb, p0b, _, sb = _trace(out, runs[b])
        rho_a, rho_b = sa.get("phases.liquid.rho0"), sb.get("phases.liquid.rho0")
        assert (rho_a, rho_b) == (1000.0, 500.0)
        err_t = _rel(tb, ta)
        err_p = _rel((pb - p0b) / rho_b, (pa - p0a) / rho_a)
        print(f"{a} vs {b}: time {err_t:.2e}, gauge/rho_l {err_p:.2e}, "
              f"absolute p/rho_l {_rel(pb / rho_b, pa / rho_a):.2e}")
        assert err_t < 1e-6 and err_p < 1e-6, (a, b, err_t, err_p)


# -- bad output directory ----------------------------------------------------------

@pytest.mark.parametrize("where", ["parent_is_a_file", "is_a_file"])
def test_invalid_out_is_refused_before_computing(tiny, tmp_path, where):
    path, _ = tiny
    blocker = write(tmp_path / "blocker", "keep me")
    out = blocker / "sweep" if where == "parent_is_a_file" else blocker
    proc = cli("sweep", str(path), "--out", str(out), "-q", cwd=tmp_path)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --out:"), proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blocker"]
    assert blocker.read_text() == "keep me"


def test_invalid_out_in_process_computes_nothing(tiny, tmp_path, monkeypatch):
    _, camp = tiny
    blocker = write(tmp_path / "blocker", "")
    monkeypatch.setattr(sweep_mod, "compute_run", lambda *a: pytest.fail("computed"))
    with pytest.raises(sweep_mod.InputError) as err:
        sweep(camp, blocker / "sweep", progress=False)
    assert err.value.field == "--out"


# -- failed runs -------------------------------------------------------------------

def test_unstable_run_is_recorded_failed_and_the_others_complete(serial, tmp_path):
    camp = load_campaign(write(tmp_path / "shock.toml", SHOCK))
    out = tmp_path / "shock"
    index = sweep(camp, out, progress=False).set_index("case")
    if index.loc["escape", "status"] == "complete":
        pytest.skip("the shock tube with right.u = 500 m/s no longer goes unstable; "
                    "pick another cheap failing scene (the monkeypatched test still covers the path)")
    assert index.loc["escape", "status"] == "failed"
    assert index.loc["calm", "status"] == "complete"
    assert index.loc["receding", "status"] == "complete"
    runs = {r.name: r for r in camp.runs}
    failed = run_path(out, runs["escape"])
    assert not is_complete(failed)
    with read_run(failed) as ds:
        assert ds.attrs["status"] == "failed"
        assert ds.attrs["failure"].startswith("unstable at t = ")
    # a failed run is a result: not recomputed by a plain rerun, only with force
    before = stamps(out)
    again = sweep(camp, out, progress=False)
    assert stamps(out) == before
    assert list(again["status"]) == ["complete", "complete", "failed"]
    sweep(camp, out, force=True, progress=False)
    assert stamps(out)[failed.name] != before[failed.name]


def test_simulation_failure_of_one_case_is_recorded(tiny, serial, tmp_path, monkeypatch, capfd):
    """The same bookkeeping with a failure injected into one case of the tiny
    campaign (independent of which scenes the engine happens to fail on)."""
    _, camp = tiny
    real = sphimpact_engine.simulate

    def flaky(scene, progress=None, comm=None):
        result = real(scene, progress)
        if scene.name == "A2_cfs":
            result.status = "failed"
            exc = SimulationFailure(0.01, 3, "non-finite state", "")
            result.failure = str(exc)
            exc.result = result
            raise exc
        return result

    monkeypatch.setattr(sphimpact_engine, "simulate", flaky)
    index = sweep(camp, tmp_path / "flaky", progress=False).set_index("case")
    assert index.loc["A2_cfs", "status"] == "failed"
    assert (index.drop(index="A2_cfs")["status"] == "complete").all()
    assert "A2_cfs: unstable at t = 0.01 s" in capfd.readouterr().err
    assert pd.read_csv(tmp_path / "flaky" / "index.csv").set_index("case").loc["A2_cfs", "status"] == "failed"


def test_timing_of_the_tiny_serial_sweep(serial):
    """Six runs, each well under a second once compiled."""
    _, index, elapsed = serial
    print(f"tiny serial sweep: {elapsed:.2f} s including compile "
          f"{index['compile_time_s'].max():.2f} s; run wall times {list(index['wall_time_s'].round(3))}")
    assert (index["wall_time_s"] < 1.0).all()
