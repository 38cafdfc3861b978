"""The run: one scene from its initial particles to t_end, with snapshots,
progress and the RunResult.

``simulate`` drives an engine through its driver interface
(engine/assembly.py): the Engine for one process, or
parallel/decomposition.DecomposedEngine for one run over several MPI ranks.
Both step with the same compiled stepping loop (engine/stepper.py); this
module only decides where each call stops (the next snapshot or progress
report), grows the diagnostics buffer, streams the snapshots to a scratch
file as they are taken (io/snapshots.SnapshotStream: memory holds one),
checks the volume balance of the steps each call recorded (a health check
of the whole state, docs/METHOD.md §3.4) and assembles the result by the
named diagnostics rows (engine/diagnostics.DiagnosticRows).
"""
from __future__ import annotations

import time

import numba
import numpy as np

from sphimpact import __version__
from sphimpact.config.checks import MAX_VOLUME_IMBALANCE, check_value
from sphimpact.config.estimate import check_resources, record_rate, rhs_per_step
from sphimpact.engine.diagnostics import (FAILURE_QUANTITY, INTERRUPTED, PROBE_METHOD,
                                          VOLUME_IMBALANCE)
from sphimpact.errors import RunInterrupted, SimulationFailure
from sphimpact.interrupts import sigint_flag
from sphimpact.io.result import RunResult
from sphimpact.io.snapshots import SnapshotStream

#: Columns of the diagnostics buffer allocated at first (it doubles when full).
INITIAL_COLUMNS = 4096
#: Wall time of one stepper call the driver aims at: Ctrl-C is answered
#: between calls, so within about this (a call always does at least one step).
CALL_SECONDS = 0.25


def make_engine(scene, setup, comm=None):
    """The engine of a scene: decomposed over ``comm``'s ranks when it has more than one."""
    if comm is not None and comm.Get_size() > 1:
        from sphimpact.parallel.decomposition import DecomposedEngine
        return DecomposedEngine(scene, setup, comm)
    from sphimpact.engine.assembly import Engine
    return Engine(scene, setup)


def simulate(scene, progress=None, comm=None) -> RunResult | None:
    """Run one scene to numerics.t_end and return its RunResult.

    ``progress(t, t_end)`` is called about every 1 % of simulated time; a
    progress object with ``compiling(effects)`` and ``compiled(seconds)``
    methods hears about the JIT compile before the stepping starts.
    ``comm``: an MPI communicator of more than one rank decomposes the run over
    its ranks (parallel/decomposition.py); the result is returned on its rank
    0, None on the others. Raises InputError when the run cannot fit this
    machine (config/estimate.py), SimulationFailure (with ``.result``, the
    partial RunResult marked failed, on rank 0) when the run goes unstable,
    RunInterrupted on Ctrl-C (answered within about CALL_SECONDS). The
    result's ``snapshots`` are streamed to a scratch file while the run goes
    (io/snapshots.SnapshotStream, a read-only mapping), which lives as long
    as the result."""
    check_resources(scene)
    setup = scene.case.build(scene)
    engine = make_engine(scene, setup, comm)
    t_end = float(scene.data["numerics"]["t_end"])
    snap_every = float(scene.data["output"]["snapshot_every"])
    rows = engine.rows

    # Compile (or load from the cache) every kernel this scene uses, timed apart.
    if hasattr(progress, "compiling"):
        progress.compiling(engine.effects)
    t_c = time.perf_counter()
    y = engine.start(setup.y.copy())
    dt0 = engine.dt(y)
    buf = np.empty((rows.n, 2))
    engine.record_start(y, buf)
    engine.warm_up(y, buf)
    compile_time = time.perf_counter() - t_c
    if hasattr(progress, "compiled"):
        progress.compiled(compile_time)

    t_w = time.perf_counter()
    col0 = buf[:, 0].copy()
    cap = min(int(1.1 * t_end / dt0) + 64, INITIAL_COLUMNS) if dt0 > 0 else INITIAL_COLUMNS
    buf = np.empty((rows.n, cap))
    buf[:, 0] = col0
    # the snapshots go to a scratch file as they are taken (io/snapshots.py); it
    # is removed on every way out but one: a failed run's partial result keeps it
    snaps = SnapshotStream()
    try:
        return _step(scene, setup, engine, y, buf, snaps, t_end, snap_every, dt0, progress,
                     comm, t_w, compile_time)
    except BaseException as exc:
        if getattr(getattr(exc, "result", None), "snapshots", None) is not snaps:
            snaps.close()
        raise


def _step(scene, setup, engine, y, buf, snaps, t_end, snap_every, dt0, progress, comm, t_w,
          compile_time):
    """simulate's stepping to t_end, the snapshots into ``snaps``, and the result."""
    rows = engine.rows
    snap_t = [0.0]
    monitor = scene.case.monitor(scene, setup)     # a case's checks between steps (or None)
    next_check = monitor.next_check(0.0) if monitor is not None else np.inf
    t, nstep, status, bad, detail = 0.0, 0, 0, -1, ""
    # the volume balance's health check (docs/METHOD.md §3.4; NaN, never
    # failing, in an open domain)
    max_imbalance = float(check_value(scene.data, MAX_VOLUME_IMBALANCE.path))
    k_snap = 1
    report_every = 0.01 * t_end
    next_report = report_every
    budget = 16                                   # steps per call, adapted to CALL_SECONDS
    # (a snapshot's write is a netCDF call: Ctrl-C only flags, answered between calls)
    with sigint_flag() as interrupted, np.errstate(all="ignore"):
        snaps.add(engine.snapshot(y))
        while t < t_end * (1.0 - 1e-12):
            t_stop = min(k_snap * snap_every, next_report, next_check)
            n0, w0 = nstep, time.perf_counter()
            status, bad = engine.advance(y, t_stop, 1e-6 * dt0, buf, budget, interrupted)
            t, nstep = engine.t, engine.step
            if status == INTERRUPTED:
                raise RunInterrupted(t)
            if status:
                break
            status, detail = _volume_check(engine, buf, n0 + 1, nstep + 1, max_imbalance)
            if status:
                break
            per_step = (time.perf_counter() - w0) / max(nstep - n0, 1)
            budget = int(min(max(CALL_SECONDS / max(per_step, 1e-9), 1), 2**40))
            if nstep + 1 >= buf.shape[1]:
                buf = np.concatenate((buf, np.empty_like(buf)), axis=1)
            if t >= next_check * (1.0 - 1e-12):
                monitor.check(engine, y, t)
                next_check = monitor.next_check(t)
            if t >= k_snap * snap_every * (1.0 - 1e-12) or t >= t_end * (1.0 - 1e-12):
                snaps.add(engine.snapshot(y))
                snap_t.append(t)
                while k_snap * snap_every <= t * (1.0 + 1e-12):
                    k_snap += 1
            if t >= next_report * (1.0 - 1e-12):
                if progress is not None:
                    progress(t, t_end)
                while next_report <= t * (1.0 + 1e-12):
                    next_report += report_every
        wall = time.perf_counter() - t_w
        if status and snap_t[-1] != t:
            snaps.add(engine.snapshot(y))          # a failed run's last state
            snap_t.append(t)
    if not status and engine.is_root and wall > 5.0 and comm is None:
        # particle-RHS/s, for the dry-run estimates
        record_rate(engine.d, setup.y.shape[1] * nstep * rhs_per_step(scene.data) / wall)

    buf = buf[:, :nstep + 1]
    if not status:
        # the filling ratio and void flags of the final state
        buf[rows.fill, nstep], buf[rows.void, nstep], buf[rows.fill_bulk, nstep] = \
            engine.final_void(y)
    extra = engine.finish()
    extra = {"n_pairs": int(engine.pairs), **extra}     # (all ranks: a reduction under MPI)
    # what sets the summation order (engine/threads.py, docs/METHOD.md §7.4): a run
    # repeats bit for bit for a given thread and rank count (a decomposed run's
    # engine records its ranks), not across them
    extra["threads"] = int(numba.get_num_threads())
    extra.setdefault("mpi_ranks", 1)
    if monitor is not None:
        extra.update(monitor.attrs())
    if not engine.is_root:
        if status:
            raise SimulationFailure(t, int(bad), FAILURE_QUANTITY[status], detail)
        return None
    return _result(scene, setup, engine, buf, snaps, snap_t, nstep, wall, compile_time, extra,
                   status, t, bad, detail)


def void_fraction(engine, buf):
    """1 - sum(omega) / |Omega| per column of the diagnostics buffer ``buf``
    (the global volume balance, docs/METHOD.md §3.4; NaN in an open domain)."""
    rows = engine.rows
    volume = buf[rows.volume:rows.volume + rows.n_phase].sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        measure = engine.domain_measure(buf[rows.t], buf)
        if not np.all(np.isfinite(measure)):
            return np.full(buf.shape[1], np.nan)
        return 1.0 - volume / measure


def _volume_check(engine, buf, c0, c1, limit):
    """(status, detail) of the volume balance over columns c0 .. c1 - 1: a run
    whose particle volumes stop tiling its closed domain (a void cavity, or
    volumes outgrowing it) has gone wrong even when every particle's state is
    finite and positive, so it stops as unstable."""
    void = void_fraction(engine, buf[:, c0:c1])
    over = np.flatnonzero(np.abs(void) > limit)     # (a NaN: the stepper's own check)
    if not over.size:
        return 0, ""
    k = c0 + int(over[0])
    v = float(void[over[0]])
    what = "a void (volume shortfall)" if v > 0 else "particle volumes outgrowing the domain"
    t_k = buf[engine.rows.t, k]
    return VOLUME_IMBALANCE, (
        f"(step {k}{'' if t_k == engine.t else f', t = {t_k:.6g} s'}): 1 - sum(omega)/|Omega| "
        f"= {v:+.4g}, {what}, beyond numerics.max_volume_imbalance = {limit:g}; lower "
        f"numerics.cfl or refine numerics.dx")


def _finite_or_nan(row):
    """A copy of a buffer row with inf (a minimum over no particle) as NaN."""
    return np.where(np.isfinite(row), row, np.nan)


def _result(scene, setup, engine, buf, snaps, snap_t, nstep, wall, compile_time, extra,
            status, t, bad, detail="") -> RunResult:
    """The RunResult from the diagnostics buffer, by its named rows."""
    rows = engine.rows
    npr, nip, nph = rows.n_probe, rows.n_iface, rows.n_phase
    num = scene.data["numerics"]
    iface = buf[rows.iface:rows.iface + 2 * nip]
    volume = buf[rows.volume:rows.volume + nph].copy()
    with np.errstate(invalid="ignore", divide="ignore"):
        pressure = buf[rows.pvol:rows.pvol + nph] / volume
    void = void_fraction(engine, buf)
    result = RunResult(
        scene_toml=scene.to_toml(), scene=scene.data, dim=engine.d, effects=engine.effects,
        phase_names=setup.phase_names, probe_names=[pr.name for pr in setup.probes],
        probe_method=PROBE_METHOD, time=buf[rows.t].copy(), dt=buf[rows.dt].copy(),
        probe_pressure=buf[rows.probe:rows.probe + npr].copy(),
        phase_mass=buf[rows.mass:rows.mass + nph].copy(),
        kinetic_energy=buf[rows.ke].copy(),
        potential_energy=buf[rows.pe].copy(),
        internal_energy=buf[rows.ie].copy(),
        filling_min=buf[rows.fill].copy(),
        phase_volume=volume, phase_pressure=pressure, void_fraction=void,
        void_particles=buf[rows.void].copy(),
        filling_min_bulk=_finite_or_nan(buf[rows.fill_bulk]),
        interface_names=[name for name, _, _ in setup.interface_probes],
        interface_phase=[setup.phase_names[k] for _, _, k in setup.interface_probes],
        interface_height=iface[0::2].copy(),
        interface_velocity=iface[1::2].copy(),
        snapshot_time=np.array(snap_t),
        snapshots=snaps,
        p0=setup.p0, impact_number=setup.impact_number,
        scale=float(scene.data["scene"].get("scale", 1.0)),
        scaling_law=str(scene.data["scene"].get("scaling_law", "none")),
        n_particles=setup.y.shape[1], n_steps=nstep, wall_time_s=wall, compile_time_s=compile_time,
        extra_attrs={"n_pairs": extra.pop("n_pairs"), "integrator": num["integrator"],
                     "riemann": num["riemann"], "code_version": __version__, **extra},
        columns={col.name: (col, buf[rows.effect + k].copy())
                 for k, col in enumerate(engine.columns)},
    )
    result.case_outputs = scene.case.outputs(scene, result)
    if status:
        result.status = "failed"
        exc = SimulationFailure(t, int(bad), FAILURE_QUANTITY[status], detail)
        result.failure = str(exc)
        exc.result = result
        raise exc
    return result
