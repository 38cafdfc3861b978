"""What a run will need, estimated from its scene before anything is
allocated: particles, time steps, snapshots, memory and wall time; and the
refusal of what cannot run here (``sphimpact run --dry-run`` prints it).

Particles come from the case (``Case.particle_count``: its geometry, no
particle made). The time step is the stepper's rule at the initial spacing,
dt = C eta dx / c_max, and dt <= 0.25 sqrt(eta dx / g) with gravity
(docs/METHOD.md §2.7; a gas pocket compressed later takes smaller steps).
Memory is the engine's arrays per particle (state, Runge-Kutta stages,
primitives, the active effects' work arrays, the neighbour and pair lists
at the kernel's neighbour count), the snapshot being taken with its
transient copies (the snapshots go to a scratch file as they are taken,
io/snapshots.py) and the per-step diagnostics buffer, plus the process
itself. Disk is the snapshots' bytes uncompressed (an upper bound: zlib
keeps most of float64 noise), needed in the temporary directory while the
run goes (``tempfile.gettempdir()``, TMPDIR) and again in the output file. Wall
time uses the particle-RHS rate (particles times right-hand sides per
second: a step of an s-stage integrator costs s right-hand sides) of the
last runs on this machine (each run of more than a few seconds records its
rate per dimension, ``record_rate``, in the user's cache directory), else
the rates ``benchmarks/`` measured on the 2-core reference machine.

Standard library only (the CLI checks before the engine is imported).
"""
from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from sphimpact.config.refine import finest_spacing
from sphimpact.config.specs import err

__all__ = ["Estimate", "estimate", "check_resources", "available_memory", "available_disk",
           "record_rate", "machine_rate", "rhs_per_step"]

#: Bytes of a Python process with the package, numpy and numba loaded.
PROCESS_BYTES = 250 * 2**20
#: Unordered interacting pairs per particle at eta = 1.5 (support 2h = 3 dx:
#: 1D 3, 2D about 14, 3D about 57), times (eta / 1.5)^d; candidates within
#: the Verlet skin are 1.4 times more.
PAIRS_PER_PARTICLE = {1: 3.0, 2: 14.0, 3: 57.0}
#: Particle-RHS per second of one run on one core (whole runs, compile apart,
#: docs/METHOD.md §7.4): 1D R1 (gas column, 12,026 RK4 steps of 120
#: particles) about 2e6, 2D R1 at 15,000 particles about 4.5e5.
RATE = {1: 2.0e6, 2: 4.5e5, 3: 1.0e5}
MAX_SNAPSHOTS = 100_000
#: Snapshots' worth of memory while one is taken: the snapshot and its copy
#: in particle order on one process; on rank 0 of a decomposed run the
#: gathered state (ranks' parts and their sorted copy) and the snapshot
#: (parallel/decomposition.DecomposedEngine.snapshot), at most three.
SNAPSHOT_COPIES = 3
#: Refuse when the estimate exceeds this share of the available memory.
MEMORY_SHARE = 0.9


@dataclass(frozen=True)
class Estimate:
    particles: int
    dt: float                 # s, initial time step
    steps: float
    snapshots: int
    memory: float             # bytes, peak
    wall: float               # s, at RATE (compile time apart)
    # the parts of the memory, and whether gravity sets the time step
    memory_particles: float = 0.0
    memory_snapshots: float = 0.0     # the snapshot being taken (SNAPSHOT_COPIES)
    memory_steps: float = 0.0
    disk: float = 0.0                 # bytes, the snapshots in the scratch file
    gravity_dt: bool = False
    measured_rate: bool = False   # the wall time is from this machine's runs

    def lines(self) -> list[str]:
        return [f"particles    {self.particles:,}",
                f"time step    {self.dt:.3g} s (initial, CFL)",
                f"steps        {self.steps:,.0f}",
                f"snapshots    {self.snapshots:,}",
                f"memory       {_gib(self.memory)} (peak; this machine has "
                f"{_gib(available_memory())} available)",
                f"disk         {_gib(self.disk)} of snapshots at most, in {tempfile.gettempdir()} "
                f"while running ({_gib(available_disk())} free) and in the output file",
                f"wall time    {_duration(self.wall)} on one core ("
                + ("at the rate of the last runs here" if self.measured_rate else
                   "at the reference machine's rate; no run recorded here yet")
                + "), plus the one-off JIT compile (1-3 min) when this effect set is not cached"]


def _gib(b: float) -> str:
    if not math.isfinite(b):
        return "inf"
    return f"{b / 2**30:.3g} GiB" if b >= 2**30 else f"{b / 2**20:.3g} MiB"


def _duration(s: float) -> str:
    if not math.isfinite(s):
        return "inf"
    if s < 120:
        return f"{s:.2g} s"
    if s < 7200:
        return f"{s / 60:.3g} min"
    return f"{s / 3600:.3g} h"


def available_memory() -> float:
    """Bytes available for a new run (Linux MemAvailable, else the physical memory)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return math.inf


def available_disk() -> float:
    """Bytes free in the temporary directory, where a run streams its snapshots."""
    try:
        return float(shutil.disk_usage(tempfile.gettempdir()).free)
    except OSError:
        return math.inf


def _rates_file() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "sphimpact" / "rates.json"


def _rate_key(dim: int) -> str:
    # particle-RHS/s; the former "1d"/"2d" entries (particle-steps/s, whatever
    # the integrator) are not read
    return f"{dim}d_rhs"


def rhs_per_step(data: dict) -> int:
    """Right-hand sides per time step of a resolved scene's integrator (its stages)."""
    from sphimpact.engine.integrator import INTEGRATORS
    return len(INTEGRATORS[data["numerics"]["integrator"]].b)


def machine_rate(dim: int) -> float | None:
    """Particle-RHS/s of the last runs of dimension ``dim`` here, or None."""
    try:
        return float(json.loads(_rates_file().read_text())[_rate_key(dim)])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def record_rate(dim: int, rate: float) -> None:
    """Remember a run's particle-RHS/s (a running mean with the previous
    ones); best effort: a read-only or missing cache directory is ignored."""
    if not (math.isfinite(rate) and rate > 0):
        return
    path = _rates_file()
    try:
        data = json.loads(path.read_text()) if path.exists() else {}
        old = data.get(_rate_key(dim))
        data[_rate_key(dim)] = rate if old is None else 0.5 * (float(old) + rate)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}")
        tmp.write_text(json.dumps(data))
        os.replace(tmp, path)
    except (OSError, ValueError, TypeError):
        pass


def _bytes_per_particle(d: int, effects, n_stages: int, eta: float, threads: int) -> float:
    rows = 2 * d + 2
    b = rows * 8 * (1 + n_stages + 1)          # y, the stage derivatives, the stage state
    b += (4 + d) * 8 + 8 + 8 + 8               # primitives, phase, kernel sums, x at the build
    if "muscl" in effects:
        b += (d * d + (1 + d) * d) * 8 * (1 + (threads if threads > 1 else 0))
    if "renormalization" in effects:
        b += d * d * 8
    if "shifting" in effects:
        b += 2 * d * 8 + 1
    if threads > 1:
        b += threads * rows * 8
    pairs = PAIRS_PER_PARTICLE.get(d, 57.0) * (eta / 1.5) ** d
    b += pairs * (2 * 8 + 2 * 8 + 2 * d * 8)   # stage pairs: i, j, r, F, e, A
    b += 1.4 * pairs * 2 * 8                   # candidates
    return b


def initial_step(scene) -> tuple[float, float, bool]:
    """The stepper's rule at the initial, finest spacing (docs/METHOD.md §2.7):
    (dt, steps to t_end at dt, whether the gravity limit 0.25 sqrt(h/g) sets
    dt rather than CFL h / c_max over the phases in use)."""
    data = scene.data
    num = data["numerics"]
    c_max = max(data["phases"][p]["c0"] for p in scene.phases)
    h = num["eta"] * finest_spacing(data)     # the step is set by the smallest h
    dt, gravity_dt = num["cfl"] * h / c_max, False
    g = data["scene"].get("gravity", 0.0)
    if g > 0 and 0.25 * math.sqrt(h / g) < dt:
        dt, gravity_dt = 0.25 * math.sqrt(h / g), True
    return dt, (num["t_end"] / dt if dt > 0 else math.inf), gravity_dt


def estimate(scene, threads: int = 1) -> Estimate:
    """The needs of a validated scene (see the module docstring)."""
    data = scene.data
    num = data["numerics"]
    d = scene.dim
    n = int(scene.case.particle_count(data))
    with _no_overflow():
        dt, steps, gravity_dt = initial_step(scene)
        snaps = num["t_end"] / data["output"]["snapshot_every"] + 2
    effects = scene.implied_effects()
    n_stages = rhs_per_step(data)
    with _no_overflow():
        part_bytes = n * _bytes_per_particle(d, effects, n_stages, num["eta"], threads)
        one_snap = n * (2 * d + 6) * 8                # 2d + 6 fields of float64/int64
        snap_bytes = SNAPSHOT_COPIES * one_snap        # streamed to disk (io/snapshots.py)
        disk = min(snaps, 1e300) * one_snap
        n_rows = 17 + 4 * len(scene.phases)
        diag_bytes = 3 * n_rows * min(steps, 1e300) * 8            # grown by doubling, then sliced
        memory = PROCESS_BYTES + part_bytes + snap_bytes + diag_bytes
        rate = machine_rate(d)
        wall = n * steps * n_stages / (rate or RATE.get(d, 1.0e5))
    return Estimate(n, dt, steps, int(min(snaps, 1e18)), memory, wall, part_bytes, snap_bytes,
                    diag_bytes, disk, gravity_dt, rate is not None)


class _no_overflow:
    """Float overflow (e.g. t_end = 1e308 over a tiny dt) gives inf, not an exception."""

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        return exc_type is OverflowError


def check_resources(scene, threads: int = 1) -> Estimate:
    """The estimate, or an InputError naming the key to change when the run
    cannot be done on this machine (too many snapshots, more memory than is
    available, or more disk for the snapshots than the temporary directory
    has free)."""
    est = estimate(scene, threads)
    if not est.snapshots <= MAX_SNAPSHOTS:
        raise err("output.snapshot_every", f"gives {est.snapshots:.3g} snapshots over t_end = "
                                           f"{scene.get('numerics.t_end')!r} s (at most "
                                           f"{MAX_SNAPSHOTS:,}); choose a larger interval")
    avail = available_memory()
    if not est.memory <= MEMORY_SHARE * avail:
        # name the key behind it: the particles (with the snapshot being taken)
        # alone, else the per-step diagnostics
        if PROCESS_BYTES + est.memory_particles + est.memory_snapshots > MEMORY_SHARE * avail:
            field, fix = "numerics.dx", (f"{est.particles:.3g} particles; choose a coarser dx "
                                         "or a machine with more memory")
        elif est.gravity_dt:
            field, fix = "scene.gravity", (f"{est.steps:.3g} steps of {est.dt:.3g} s (the "
                                           "gravity limit 0.25 sqrt(h/g) sets the step)")
        else:
            field, fix = "numerics.t_end", (f"{est.steps:.3g} steps of {est.dt:.3g} s (dt = "
                                            "cfl eta dx / c_max); shorten t_end, or use a "
                                            "coarser dx")
        raise err(field, f"the run needs about {_gib(est.memory)}, more than the "
                         f"{_gib(avail)} available here: {fix}")
    free = available_disk()
    if not est.disk <= free:
        raise err("output.snapshot_every", f"{est.snapshots:,} snapshots of {est.particles:,} "
                                           f"particles need up to {_gib(est.disk)} on disk, more "
                                           f"than the {_gib(free)} free in "
                                           f"{tempfile.gettempdir()} (TMPDIR), where the run "
                                           "streams them: choose a larger interval, or set "
                                           "TMPDIR to a larger disk")
    return est
