"""`sphimpact sweep`: run a campaign's calculation matrix, resumable, over MPI.

Layout of a sweep directory:
    runs/<run_id>.nc   one file per run, written atomically (store.write_run);
                       a run is done when its file is complete (store.is_complete)
    index.csv          parameters, status, costs and first peak of every run,
                       rebuilt from the run files after every sweep

Resuming: runs whose file is complete or marked failed are skipped
(``force`` redoes them); truncated or corrupt files are recomputed; stale
temporary files of a killed sweep are removed at start.

Claims: a run is computed by whoever holds the exclusive lock (flock) on
``runs/.<run id>.claim``, held from the claim until the run is stored; after
taking it the run's state is read again, and a run stored since this sweep
started (by another process) is not redone. So every process working on a
directory - the ranks of one sweep under MPI, or sweeps started in two
shells, with or without ``--force`` - computes each run once, and none ever
removes what another one is writing: a temporary file or claim is stale only
when nobody holds its claim's lock (the lock dies with its process, also on
SIGKILL).

MPI: under ``mpiexec -n N`` the runs are handed out dynamically, most
expensive first: each rank claims the next unclaimed run, so each run is
computed by exactly one rank and no rank waits on another (an MPI one-sided
counter would stall while its owner computes, as MPI gives no asynchronous
progress by default). Results equal the serial ones (every run is
deterministic and independent). Plain ``sphimpact sweep`` needs no launcher.

Ranks per run: with ``ranks_per_run = K`` (``--ranks-per-run K``) the ranks
form groups of K consecutive ranks (the last may be smaller); a group's first
rank claims runs for the group, and each run is decomposed over the group's
ranks (parallel/decomposition.py): fewer runs than ranks still use every rank.
"""
from __future__ import annotations

import os
import socket
import sys
import time
from pathlib import Path

import pandas as pd

from sphimpact.workflow.campaign import Campaign, Run
from sphimpact.errors import InputError, RunInterrupted, SimulationFailure
from sphimpact.parallel import mpi as _mpi

# re-exported (sweep.mpi_comm, sweep.MPI_ENV): the rank set a sweep runs on (mpi.py)
MPI_ENV = _mpi.MPI_ENV
mpi_comm = _mpi.mpi_comm

def run_path(out: Path, run: Run) -> Path:
    return out / "runs" / f"{run.run_id}.nc"


def check_output_dir(out: Path) -> None:
    """Fail before any computing if the sweep directory cannot be written."""
    try:
        (out / "runs").mkdir(parents=True, exist_ok=True)
        probe = out / "runs" / f".write-test-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise InputError("--out", f"cannot write to {out} ({exc.strerror or exc}); "
                                  "choose a writable directory") from None


def run_state(out: Path, run: Run) -> str:
    """"complete", "failed" or "pending" (missing, truncated or corrupt file)."""
    from sphimpact.io.store import is_complete
    path = run_path(out, run)
    if not path.exists():
        return "pending"
    if is_complete(path):
        return "complete"
    try:
        import netCDF4
        with netCDF4.Dataset(path) as nc:
            if getattr(nc, "status", "") == "failed" and "probe_pressure" in nc.variables:
                return "failed"
    except Exception:
        pass
    return "pending"


def estimated_cost(run: Run) -> float:
    """Particle-steps estimate of a run (its case's, cases/base.Case.cost)."""
    return run.scene.case.cost(run.scene)


class _RunProgress:
    """The running run's progress as the postfix of the sweep's bar: its name,
    the JIT compile, then its share of simulated time (engine/driver.simulate)."""

    def __init__(self, bar, name: str):
        self.bar = bar
        self.name = name

    def _show(self, text: str) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(f"{self.name}: {text}")

    def compiling(self, effects) -> None:
        self._show("compiling kernels")

    def compiled(self, seconds: float) -> None:
        self._show("0 %")

    def __call__(self, t: float, t_end: float) -> None:
        self._show(f"{100 * t / t_end:.0f} %")


def compute_run(out: Path, run: Run, comm=None, progress=None) -> str:
    """Simulate one run (over the ranks of ``comm`` if given) and store it
    (from the group's first rank); returns its status."""
    from sphimpact.engine.driver import simulate
    from sphimpact.io.store import write_run
    path = run_path(out, run)
    try:
        result = simulate(run.scene, progress=progress, comm=comm)
    except SimulationFailure as exc:
        if exc.result is not None:
            write_run(exc.result, path)
            _say(f"sphimpact sweep: {run.name}: {exc}")
        return "failed"
    if result is not None:
        write_run(result, path)
    return "complete"


class Claim:
    """This process's claim on a run: the exclusive lock on its claim file."""

    def __init__(self, fd: int, path: Path):
        self.fd = fd
        self.path = path

    def release(self) -> None:
        """Remove the claim file (while still holding its lock), then unlock."""
        if self.fd < 0:
            return
        try:
            self.path.unlink()
        except FileNotFoundError:
            pass
        os.close(self.fd)        # (releases the lock)
        self.fd = -1


def claim_run(out: Path, run_id: str) -> Claim | None:
    """Claim a run (see the module docstring); None when another process holds it."""
    import fcntl
    path = out / "runs" / f".{run_id}.claim"
    while True:
        fd = os.open(path, os.O_CREAT | os.O_RDWR, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return None
        try:   # the previous holder may have removed the file before we locked it
            if os.fstat(fd).st_ino == os.stat(path).st_ino:
                break
        except FileNotFoundError:
            pass
        os.close(fd)
    os.ftruncate(fd, 0)
    os.write(fd, f"{socket.gethostname()} {os.getpid()}\n".encode())
    return Claim(fd, path)


def _clean_stale(out: Path) -> None:
    """Temporary files and claims left by killed processes: those whose run
    nobody holds the claim of (a live sweep's files are left alone)."""
    runs = out / "runs"
    for f in list(runs.glob(".*.claim")) + list(runs.glob(".*.tmp-*")):
        run_id = f.name[1:].split(".")[0]
        c = claim_run(out, run_id)
        if c is None:
            continue                     # held: someone is computing that run
        try:
            if f.suffix != ".claim":
                f.unlink()
        except OSError:
            pass
        c.release()
    for f in out.glob(".index.csv.tmp-*"):
        host, _, pid = f.name[len(".index.csv.tmp-"):].rpartition("-")
        if (not host or host == socket.gethostname()) and not _alive(pid):
            try:                         # (another host's: left alone)
                f.unlink()
            except OSError:
                pass


def _alive(pid_text: str) -> bool:
    """Whether a process of this machine with that pid runs (True when unsure)."""
    try:
        os.kill(int(pid_text), 0)
    except ValueError:
        return True
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _take(out: Path, run: Run, force: bool, started: float):
    """The claim of a run still to be computed, or None: held by another
    process, or stored meanwhile (after ``started``, or at all without force)."""
    c = claim_run(out, run.run_id)
    if c is None:
        return None
    path = run_path(out, run)
    state = run_state(out, run)
    if state != "pending" and (not force or path.stat().st_mtime >= started):
        c.release()
        return None
    return c


def _dynamic_schedule(comm, out: Path, order, work, take, group=None):
    """Each rank (or each group of ranks, ``group`` its communicator) walks
    the runs in ``order`` (most expensive first) and computes those it claims
    (``take``): dynamic load balancing with no rank idling as a master and no
    reliance on MPI progress while ranks compute."""
    comm.Barrier()
    for run in order:
        c = take(run) if group is None or group.Get_rank() == 0 else None
        mine = c is not None if group is None else group.bcast(c is not None, root=0)
        if mine:
            try:
                work(run)
            finally:
                if c is not None:
                    c.release()
    comm.Barrier()


def select_runs(campaign: Campaign, only) -> list:
    """The runs named in ``only`` (case names as `--dry-run` lists them; shell
    wildcards allowed); every run when ``only`` is empty."""
    from fnmatch import fnmatchcase
    if not only:
        return list(campaign.runs)
    names = [r.name for r in campaign.runs]
    for pat in only:
        if not any(fnmatchcase(n, pat) for n in names):
            raise InputError("--only", f"no run of campaign {campaign.name!r} is named {pat!r}; "
                                       f"its runs are {', '.join(names)}")
    return [r for r in campaign.runs if any(fnmatchcase(r.name, pat) for pat in only)]


def sweep(campaign: Campaign, out, force: bool = False, progress: bool = True,
          comm=None, ranks_per_run: int = 1, only=()) -> pd.DataFrame:
    """Run every pending run of the campaign into ``out`` (only those named in
    ``only``, if given: see ``select_runs``); returns the index of every run.
    ``ranks_per_run``: ranks that share (decompose) each run, under MPI."""
    out = Path(out)
    rank = comm.Get_rank() if comm is not None else 0
    group = None
    if comm is not None and ranks_per_run > 1:
        group = comm.Split(rank // ranks_per_run, rank)
    # every rank checks (same file system, same verdict) before the first
    # collective: a bad --out then stops all ranks, instead of rank 0 exiting
    # while the others wait in the barrier below forever
    check_output_dir(out)
    started = time.time()
    if rank == 0:
        _clean_stale(out)
    if comm is not None:
        started = comm.bcast(started, root=0)
        comm.Barrier()
    chosen = select_runs(campaign, only)
    states = {r.run_id: run_state(out, r) for r in chosen}
    todo = [r for r in chosen if force or states[r.run_id] == "pending"]
    # unique by run id (two identical cases are one run), most expensive first
    uniq = {}
    for r in todo:
        uniq.setdefault(r.run_id, r)
    order = sorted(uniq.values(), key=estimated_cost, reverse=True)

    def work(run, run_progress=None):
        t0 = time.perf_counter()
        status = compute_run(out, run, group, run_progress)
        if comm is not None and (group is None or group.Get_rank() == 0):
            who = f"rank {rank}" if group is None else \
                f"ranks {rank}-{rank + group.Get_size() - 1}"
            _say(f"{who}: {run.name} {status} ({time.perf_counter() - t0:.1f} s)")
        return status

    def take(run):
        return _take(out, run, force, started)

    if comm is None:
        bar = None
        if progress and order:
            from tqdm import tqdm
            bar = tqdm(total=len(order), desc=campaign.name, unit="run", file=sys.stderr)
        try:
            for run in order:
                c = take(run)
                if c is not None:
                    try:
                        work(run, _RunProgress(bar, run.name))
                    except RunInterrupted as exc:
                        exc.run = run.name       # (the CLI names it; the sweep resumes)
                        raise
                    finally:
                        c.release()
                if bar is not None:
                    bar.update()
        finally:
            if bar is not None:
                bar.close()
    else:
        try:
            _dynamic_schedule(comm, out, order, work, take, group)
        except Exception as exc:  # a rank that fails takes the sweep down, cleanly
            _say(f"sphimpact sweep: rank {rank} failed: {exc}; aborting "
                 "(rerun the same command to resume)")
            # MPI_Abort kills every rank at once, and the process manager drops
            # output it has not forwarded yet (mpich's hydra lost this line in
            # ~15 % of cold-start aborts): give it a moment to pass it on
            time.sleep(1.0)
            comm.Abort(1)
    index = None
    if rank == 0:
        _clean_stale(out)
        index = build_index(campaign, out)
    if comm is not None:
        index = comm.bcast(index, root=0)
    return index


def _say(line: str) -> None:
    """One line on stderr in one write: print() writes the text and its newline
    separately (stderr is write-through when piped), and under mpiexec another
    rank's line can land between the two."""
    sys.stderr.write(line + "\n")
    sys.stderr.flush()


def build_index(campaign: Campaign, out) -> pd.DataFrame:
    """index.csv from the run files (the files are the truth), written atomically."""
    from sphimpact.workflow.analysis import summary
    from sphimpact.io.store import read_run
    out = Path(out)
    rows = []
    for run in campaign.runs:
        row = run.parameters()
        path = run_path(out, run)
        row["file"] = str(path.relative_to(out))
        row["status"] = "pending"
        try:   # one read per file: a missing, truncated or corrupt file is pending
            ds = read_run(path)
        except Exception:
            ds = None
        if ds is not None and "probe_pressure" in ds:
            row.update(summary(ds))   # status from the file: complete or failed
        rows.append(row)
    index = pd.DataFrame(rows)
    tmp = out / f".index.csv.tmp-{socket.gethostname()}-{os.getpid()}"
    index.to_csv(tmp, index=False, float_format="%.10g")
    os.replace(tmp, out / "index.csv")
    return index


def dry_run_table(campaign: Campaign, out=None) -> pd.DataFrame:
    rows = []
    for run in campaign.runs:
        row = run.parameters()
        if out is not None:
            row["status"] = run_state(Path(out), run)
        rows.append(row)
    return pd.DataFrame(rows)
