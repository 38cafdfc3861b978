"""One run over several MPI ranks (parallel/decomposition.py): slabs, halos,
and the decomposed run against the one-rank run.

References and tolerances:
* halo completeness (in process, no MPI): the derivative of the owned
  particles computed from owned + halo alone equals the derivative from all
  particles, up to the order of summation: asserted 1e-12 of each row's
  largest value (sums of ~30 terms of similar size; observed ~1e-15). With a
  halo one support wide instead of two the MUSCL gradients and correction
  matrices of the halo particles are incomplete and the owned derivatives
  differ far beyond round-off: asserted > 1e-8 (observed 7e-2), so
  the test can fail. Without MUSCL, renormalisation and shifting the pair
  terms read only the partners' own state: one support suffices (the halo
  depth the effects declare, physics/effects.py), asserted 1e-12 again.
* decomposed run against the serial one (mpiexec -n 2 and 3, subprocesses):
  the same steps (same dt: the all-rank minimum of the same values), states
  equal up to summation order. 1D R1 to 0.3 s: asserted 1e-11 of the peak
  and of positions, velocities and densities (observed ~5e-14); particle
  pressures 1e-9 (the liquid's stiffness rho c^2 / p ~ 2e4 turns the density
  round-off into ~4e-11); 2D coarse patch to
  0.05 s, every effect on: 1e-10 of the largest value of each probe and
  snapshot field (observed <= 1e-11; 2D amplifies round-off only after
  ~0.3 s, see the Table 2 notes).
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.assembly import Engine
from sphimpact.engine.driver import simulate
from sphimpact.engine.stepper import MODE_RHS
from sphimpact.errors import SimulationFailure
from sphimpact.io.store import read_run
from sphimpact.parallel.decomposition import DecomposedEngine, halo_lists, slab_cuts, slab_owner
from sphimpact.physics.kernels import SUPPORT
from sphimpact.physics.shifting import phase_speed_max

REPO = Path(__file__).resolve().parents[2]


# ------------------------------------------------------------------ slabs, halos

def test_slab_cuts_balance_counts():
    rng = np.random.default_rng(1)
    x = np.concatenate((rng.normal(0.0, 1.0, 30000), rng.uniform(2.0, 9.0, 10000)))
    for n_ranks in (2, 3, 5):
        hist = np.histogram(x, 4096, (x.min(), x.max()))[0]
        cuts = slab_cuts(hist, x.min(), x.max(), n_ranks)
        counts = np.bincount(slab_owner(x, cuts), minlength=n_ranks)
        assert counts.sum() == x.size and counts.size == n_ranks
        # one histogram bin holds at most ~40 particles here
        assert np.abs(counts - x.size / n_ranks).max() < 60, counts


def test_halo_lists_hold_every_particle_near_a_slab():
    rng = np.random.default_rng(2)
    x = rng.uniform(0.0, 10.0, 2000)
    cuts = np.array([-np.inf, 2.0, 2.5, 7.0, np.inf])     # slab 1 thinner than the halo
    width = 1.2
    for rank in range(4):
        mine = np.nonzero(slab_owner(x, cuts) == rank)[0]
        lists = halo_lists(x[mine], cuts, width, rank)
        assert lists[rank].size == 0
        for r in range(4):
            if r == rank:
                continue
            lo, hi = cuts[r] - width, cuts[r + 1] + width
            expect = mine[(x[mine] >= lo) & (x[mine] < hi)]
            assert np.array_equal(mine[lists[r]], expect)


# (C = 0.6: within every first-order 2D limit, reports/stability; the scene's default 0.8 needs MUSCL)
FIRST_ORDER = ["numerics.muscl=false", "numerics.renormalization=false", "numerics.shifting=false",
               "numerics.cfl=0.6"]
# the shift's local speed scale (a max over each particle's support): within
# the shift's halo of two supports, no reduction over ranks (docs/METHOD.md §3.3)
LOCAL_SPEED = ["numerics.shifting_local_speed=true"]


def _perturbed_patch(overrides=()):
    """The coarse 2D patch with every effect on (walls, corners, symmetry plane,
    gravity, two phases, MUSCL, renormalisation, shifting), positions and
    velocities perturbed so that no pair term cancels by symmetry."""
    sc = load_scene("falling_patch_2d", ["numerics.dx=0.25", *overrides])
    su = sc.case.build(sc)
    rng = np.random.default_rng(3)
    y = su.y.copy()
    y[:2] += rng.uniform(-0.03, 0.03, y[:2].shape)
    y[4:6] += y[3] * rng.uniform(-2.0, 2.0, y[4:6].shape)
    return sc, su, y


def _rhs_of(sc, su, y, idx, umax):
    e = Engine(sc, su, allocate=False, sync=True)    # sync: shifting's U_k is given
    e.allocate(su.phase[idx])
    e.ws.umax[:] = umax
    yl = np.ascontiguousarray(y[:, idx])
    dy = np.empty_like(yl)
    e.call(MODE_RHS, yl, e._nobuf, dy)
    return dy


@pytest.mark.parametrize("overrides, layers, exact", [((), 2, True), ((), 1, False),
                                                       (FIRST_ORDER, 1, True),
                                                       (LOCAL_SPEED, 2, True)],
                         ids=["all-effects-2", "all-effects-1", "first-order-1",
                              "local-speed-2"])
def test_owned_derivatives_need_the_effects_halo_depth(overrides, layers, exact):
    sc, su, y = _perturbed_patch(overrides)
    full = Engine(sc, su)
    dy_full = full.rhs(y)
    full.primitives(y)
    umax = np.zeros(su.eos.shape[0])
    phase_speed_max(full.u, full.phase, umax)        # the all-rank value of shifting
    hmax = full.h.max()
    width = layers * SUPPORT * hmax
    coord = y[1]
    cut = np.median(coord)
    scale = np.abs(dy_full).max(axis=1)
    for owned in (np.nonzero(coord < cut)[0], np.nonzero(coord >= cut)[0]):
        lo, hi = coord[owned].min(), coord[owned].max()
        rest = np.setdiff1d(np.arange(coord.size), owned)
        halo = rest[(coord[rest] > lo - width) & (coord[rest] < hi + width)]
        dy = _rhs_of(sc, su, y, np.concatenate((owned, halo)), umax)[:, :owned.size]
        err = (np.abs(dy - dy_full[:, owned]).max(axis=1) / scale).max()
        if exact:
            assert err < 1e-12, err
        else:
            assert err > 1e-8, err


class _OneRank:
    """The communicator interface DecomposedEngine reads before it decomposes."""
    def Get_rank(self):
        return 0

    def Get_size(self):
        return 2


@pytest.mark.parametrize("overrides, depth", [((), 2), (FIRST_ORDER, 1)])
def test_halo_depth_from_the_active_effects(overrides, depth):
    sc = load_scene("falling_patch_2d", ["numerics.dx=0.25", *overrides])
    assert DecomposedEngine(sc, sc.case.build(sc), _OneRank()).depth == depth


# ------------------------------------------------------------- decomposed runs

def _run_on_ranks(mpiexec, env, n, args, tmp_path):
    out = tmp_path / f"ranks{n}.nc"
    scratch = tmp_path.parent / f"{tmp_path.name}-tmp"    # TMPDIR: rank 0's snapshot stream
    scratch.mkdir(exist_ok=True)
    res = subprocess.run([mpiexec, "-n", str(n), sys.executable, "-m", "sphimpact", "run",
                          *args, "-o", str(out)], env=dict(env, TMPDIR=str(scratch)),
                         cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr
    assert res.stdout.count("wrote ") == 1, "one summary line, from rank 0"
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name], "no temporaries left"
    assert list(scratch.iterdir()) == [], "no scratch left"
    return read_run(out)


def _rel(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    return float(np.nanmax(np.abs(a - b)) / np.nanmax(np.abs(b)))


COMPILE_ONCE = """
import json
from sphimpact.config.scene import load_scene
from sphimpact.parallel.decomposition import DecomposedEngine
from sphimpact.parallel.mpi import mpi_comm
comm = mpi_comm()
sc = load_scene("shock_tube_1d", ["numerics.muscl=false", "numerics.t_end=1e-5"])
setup = sc.case.build(sc)
e = DecomposedEngine(sc, setup, comm)
y = e.start(setup.y.copy())
e.dt(y)
st = e.eng.kernel.stats
# one file per rank: two ranks printing to one stdout may interleave their lines
with open(f"stats-{comm.Get_rank()}.json", "w") as f:
    json.dump([comm.Get_rank(), sum(st.cache_hits.values()), sum(st.cache_misses.values())], f)
"""


def test_rank_zero_compiles_and_the_others_load_its_cache(mpiexec, clean_env, tmp_path):
    """With an empty cache, rank 0 compiles the stepper and the other rank
    loads it from the cache rank 0 wrote (DecomposedEngine._compile_on_root_first)
    instead of compiling the same code at the same time: numba's own
    counters of the stepper's dispatcher, per rank."""
    env = dict(clean_env, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"), NUMBA_NUM_THREADS="1")
    res = subprocess.run([mpiexec, "-n", "2", sys.executable, "-c", COMPILE_ONCE], env=env,
                         cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr[-2000:]
    stats = sorted(tuple(json.loads(f.read_text())) for f in tmp_path.glob("stats-*.json"))
    assert stats == [(0, 0, 1), (1, 1, 0)], stats     # (rank, cache hits, cache misses)


@pytest.mark.parametrize("ranks", [2, 3])
def test_1d_run_on_ranks_equals_serial(mpiexec, clean_env, ranks, tmp_path):
    args = ["--set", "numerics.t_end=0.3"]
    ref = simulate(load_scene(None, args[1:2]))
    with _run_on_ranks(mpiexec, clean_env, ranks, args, tmp_path) as ds:
        assert int(ds.attrs["mpi_ranks"]) == ranks
        assert int(ds.attrs["n_decompositions"]) > 1      # particles migrated
        assert int(ds.attrs["n_steps"]) == ref.n_steps
        assert _rel(ds["time"], ref.time) < 1e-13
        assert _rel(ds["probe_pressure"], ref.probe_pressure) < 1e-11
        assert _rel(ds["phase_mass"], ref.phase_mass) < 1e-13
        for name in ("x", "u", "rho"):
            assert _rel(ds[name], ref.snapshots[name]) < 1e-11, name
        # a particle's pressure: the liquid's stiffness rho c^2 / p ~ 2e4 times
        # the density's round-off (observed 4e-11)
        assert _rel(ds["p"], ref.snapshots["p"]) < 1e-9


def test_volume_check_stops_every_rank_at_the_serial_step(mpiexec, clean_env, tmp_path):
    """The volume balance's health check (engine/driver.py) reads the volume
    sums reduced over the ranks, so every rank stops at the same step, the one
    the serial run stops at: with the tolerance at 1e-5 the gas column's
    balance (-3.1e-5 by 0.3 s, the transport volume's drift) crosses it at
    step 1768 (margin 1e-8 against the ranks' round-off, ~1e-16). Exit code
    3, one error line, the partial result written by rank 0 marked failed."""
    sets = ["numerics.t_end=0.3", "numerics.max_volume_imbalance=1e-5"]
    with pytest.raises(SimulationFailure) as info:
        simulate(load_scene(None, sets))
    step = re.search(r"\(step (\d+)", str(info.value)).group(1)
    out = tmp_path / "ranks.nc"
    res = subprocess.run([mpiexec, "-n", "2", sys.executable, "-m", "sphimpact", "run", "-q",
                          *[a for s in sets for a in ("--set", s)], "-o", str(out)],
                         env=clean_env, cwd=tmp_path, capture_output=True, text=True,
                         timeout=900)
    assert res.returncode == 3, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert f"volume balance off (step {step}," in lines[0], lines[0]
    ds = read_run(out)
    assert ds.attrs["status"] == "failed" and f"(step {step}," in ds.attrs["failure"]


def test_moving_wall_run_on_ranks_equals_serial(mpiexec, clean_env, tmp_path):
    """The bottom wall rising at 1 m/s (wall_motion): every rank moves its
    wall table and probes with the stepper's time; the particles it pushes
    migrate between slabs."""
    sets = ["numerics.t_end=0.3", "wall_motion.law=constant", "wall_motion.wall=bottom",
            "wall_motion.velocity=1.0"]
    ref = simulate(load_scene(None, sets))
    args = [a for s in sets for a in ("--set", s)]
    with _run_on_ranks(mpiexec, clean_env, 2, args, tmp_path) as ds:
        assert "wall_motion" in ds.attrs["effects"]
        assert int(ds.attrs["n_decompositions"]) > 1
        assert int(ds.attrs["n_steps"]) == ref.n_steps
        assert _rel(ds["probe_pressure"], ref.probe_pressure) < 1e-11
        assert _rel(ds["void_fraction"], ref.void_fraction) < 1e-6
        for name in ("x", "u", "rho"):
            assert _rel(ds[name], ref.snapshots[name]) < 1e-11, name


def test_spring_wall_run_on_ranks_equals_serial(mpiexec, clean_env, tmp_path):
    """A spring-mounted bottom wall (spring_wall): its force is summed over the
    ranks' owned wall pairs at every stage (the NEED_FORCE sync point), every
    rank integrates the same wall state, so the run equals the serial one."""
    sets = ["numerics.t_end=0.3", "wall.name=bottom", "wall.mass=100", "wall.stiffness=1e6"]
    ref = simulate(load_scene(None, sets))
    args = [a for s in sets for a in ("--set", s)]
    with _run_on_ranks(mpiexec, clean_env, 2, args, tmp_path) as ds:
        assert "spring_wall" in ds.attrs["effects"]
        assert int(ds.attrs["n_steps"]) == ref.n_steps
        s_ref = ref.columns["spring_displacement"][1]
        assert np.max(np.abs(s_ref)) > 1e-3                 # the wall moved
        assert _rel(ds["spring_displacement"], s_ref) < 1e-11
        assert _rel(ds["spring_pressure"][1:], ref.columns["spring_pressure"][1][1:]) < 1e-11
        assert _rel(ds["probe_pressure"], ref.probe_pressure) < 1e-11
        for name in ("x", "u", "rho"):
            assert _rel(ds[name], ref.snapshots[name]) < 1e-11, name


def test_elastic_structure_run_on_ranks_equals_serial(mpiexec, clean_env, tmp_path):
    """The elastic obstacle (structure): each rank sums its owned particles'
    structure pairs, the boundary particles' forces are summed over the ranks
    at every stage (the NEED_FORCE sync point) and every rank integrates the
    same structure state, so the run equals the serial one (1e-10: the sums'
    order differs)."""
    sets = ["numerics.dx=0.006", "geometry.column_width=0.144", "geometry.column_height=0.288",
            "numerics.t_end=0.2", "output.snapshot_every=0.05"]
    ref = simulate(load_scene("elastic_obstacle_2d", sets))
    args = ["elastic_obstacle_2d"] + [a for s in sets for a in ("--set", s)]
    with _run_on_ranks(mpiexec, clean_env, 2, args, tmp_path) as ds:
        assert "structure" in ds.attrs["effects"]
        assert int(ds.attrs["n_steps"]) == ref.n_steps
        tip = ref.columns["structure_dx"][1]
        assert np.max(tip) > 0.01                           # the obstacle bent
        assert _rel(ds["structure_dx"], tip) < 1e-10
        assert _rel(ds["structure_force_x"][1:], ref.columns["structure_force_x"][1][1:]) < 1e-10
        for name in ("x", "u", "p"):
            assert _rel(ds[name], ref.snapshots[name]) < 1e-10, name


def test_wall_panel_run_on_ranks_equals_serial(mpiexec, clean_env, tmp_path):
    """A floor panel under a tank of water (wall_panel): each rank sums its
    owned pairs' modal loads, the driver all-reduces them at every stage, so
    the run equals the serial one."""
    sets = ["numerics.dx=0.025", "numerics.t_end=0.2", "output.snapshot_every=0.1",
            "panel.wall=floor", "panel.bottom=0.25", "panel.top=0.75", "panel.thickness=0.01",
            "panel.youngs_modulus=9.6e9", "panel.density=700", "panel.modes=1"]
    ref = simulate(load_scene("tank_at_rest_2d", sets))
    args = ["tank_at_rest_2d"] + [a for s in sets for a in ("--set", s)]
    with _run_on_ranks(mpiexec, clean_env, 2, args, tmp_path) as ds:
        assert "wall_panel" in ds.attrs["effects"]
        assert int(ds.attrs["n_steps"]) == ref.n_steps
        w = ref.columns["panel_deflection"][1]
        assert np.max(np.abs(w)) > 1e-4                     # the panel moved
        assert _rel(ds["panel_deflection"], w) < 1e-10
        for name in ("x", "u", "p"):
            assert _rel(ds[name], ref.snapshots[name]) < 1e-10, name


def test_dam_break_wall_treatment_on_two_ranks_equals_serial(mpiexec, clean_env, tmp_path):
    """The dam break's wall treatment (MUSCL wall pairs with the approach rule
    of the phase table's WAPP column, the standoff without a Fickian shift) is
    per particle and per pair: the decomposed run equals the serial one
    through the surge along the floor."""
    sets = ["numerics.dx=0.03", "numerics.t_end=0.3", "output.snapshot_every=0.1"]
    ref = simulate(load_scene("dam_break_2d", sets))
    args = ["dam_break_2d"] + [a for s in sets for a in ("--set", s)]
    with _run_on_ranks(mpiexec, clean_env, 2, args, tmp_path) as ds:
        assert "wall_muscl" in ds.attrs["effects"] and "shifting" in ds.attrs["effects"]
        assert int(ds.attrs["n_steps"]) == ref.n_steps
        assert _rel(ds["probe_pressure"], ref.probe_pressure) < 1e-10
        for name in ("x", "u", "p"):
            assert _rel(ds[name], ref.snapshots[name]) < 1e-10, name


def test_wave_impact_on_two_ranks_equals_serial(mpiexec, clean_env, tmp_path):
    """The pocket check gathers the particles from every rank and each rank
    relabels its rows by particle id: the same closure, pocket and run."""
    sets = ["numerics.dx=0.25", "geometry.face_gap=2.5", "numerics.t_end=0.15",
            "output.snapshot_every=0.05"]
    ref = simulate(load_scene("wave_impact_2d", sets))
    args = ["wave_impact_2d"] + [a for s in sets for a in ("--set", s)]
    with _run_on_ranks(mpiexec, clean_env, 2, args, tmp_path) as ds:
        assert int(ds.attrs["n_steps"]) == ref.n_steps
        # the same check at the same step (the times: the sums of the same steps)
        for key in ("pocket_closure_time", "crest_arrival_time"):
            assert float(ds.attrs[key]) == pytest.approx(ref.extra_attrs[key], rel=1e-12), key
        assert int(ds.attrs["pocket_particles"]) == ref.extra_attrs["pocket_particles"]
        assert _rel(ds["pocket_pressure"], ref.case_outputs["pocket_pressure"][2]) < 1e-10
        assert _rel(ds["wall_pressure"], ref.probe_pressure) < 1e-10
        assert np.array_equal(ds["phase"].values, ref.snapshots["phase"])
        # round-off of the summation order grows through the impact (observed
        # 6e-11 in x, 2e-10 in u at 0.15 s)
        for name in ("x", "y", "u", "v", "p"):
            assert _rel(ds[name], ref.snapshots[name]) < 1e-8, name


def test_2d_patch_on_two_ranks_equals_serial(mpiexec, clean_env, tmp_path):
    sets = ["numerics.dx=0.25", "numerics.t_end=0.05", "output.snapshot_every=0.025"]
    ref = simulate(load_scene("falling_patch_2d", sets))
    args = ["falling_patch_2d"] + [a for s in sets for a in ("--set", s)]
    with _run_on_ranks(mpiexec, clean_env, 2, args, tmp_path) as ds:
        assert ds.attrs["decomposition"] == "slabs along axis 1"   # the tank's long side
        assert int(ds.attrs["halo_particles_max"]) > 0
        assert int(ds.attrs["n_steps"]) == ref.n_steps
        assert "shifting" in ds.attrs["effects"]
        assert _rel(ds["probe_pressure"], ref.probe_pressure) < 1e-10
        assert _rel(ds["interface_velocity"], ref.interface_velocity) < 1e-10
        assert _rel(ds["filling_min"], ref.filling_min) < 1e-10
        assert _rel(ds["phase_mass"], ref.phase_mass) < 1e-13
        for name in ("x", "y", "u", "v", "p"):
            assert _rel(ds[name], ref.snapshots[name]) < 1e-10, name
        # every snapshot, streamed on rank 0 as gathered, against the serial
        # run's stream: the same phase ids, times (sums of the same steps) and
        # every other field as above
        assert ds.sizes["snapshot"] == ref.snapshots.shape[0] == 3
        assert _rel(ds["snapshot_time"], ref.snapshot_time) < 1e-13
        assert np.array_equal(ds["phase"].values, ref.snapshots["phase"])
        for name in ("rho", "mass", "volume", "h"):
            assert _rel(ds[name], ref.snapshots[name]) < 1e-10, name


def test_ranks_per_run_needs_the_ranks(clean_env, tmp_path):
    res = subprocess.run([sys.executable, "-m", "sphimpact", "sweep",
                          str(REPO / "campaigns" / "table2.toml"), "--ranks-per-run", "2",
                          "--out", str(tmp_path / "sw")], env=clean_env, cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "--ranks-per-run" in lines[0] and "mpiexec" in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_unstable_run_on_ranks_fails_as_the_serial_one(mpiexec, clean_env, tmp_path):
    """A particle escaping the tube (shock tube with right.u = 500 m/s): every
    rank stops at the same step, rank 0 writes the partial result and says
    why in one line, exit 3; the failure is the serial one (same time, same
    particle id)."""
    from sphimpact.errors import SimulationFailure
    sets = ["numerics.dx=0.02", "right.u=500.0"]
    with pytest.raises(SimulationFailure) as serial:
        simulate(load_scene("shock_tube_1d", sets))
    out = tmp_path / "esc.nc"
    res = subprocess.run([mpiexec, "-n", "2", sys.executable, "-m", "sphimpact", "run",
                          "shock_tube_1d", "-q", "-o", str(out)] +
                         [a for s in sets for a in ("--set", s)], env=clean_env, cwd=tmp_path,
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 3, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: simulation failed:"), res.stderr
    with read_run(out) as ds:
        assert ds.attrs["status"] == "failed"
        assert ds.attrs["failure"] == serial.value.result.failure
