"""One run over several MPI ranks: slab domain decomposition with halos.

``mpiexec -n N sphimpact run SCENE`` (and ``sweep --ranks-per-run N``) hand
the run's driver (engine/driver.simulate) a ``DecomposedEngine`` instead of an
``Engine``. Each rank owns the particles whose coordinate along the cut axis
lies in its slab [cut_r, cut_r+1) and keeps behind them copies of the other
ranks' particles within the halo width W of its slab (the halo). Each rank
runs the same compiled stepping loop as one process (engine/stepper.py) on
its owned + halo particles, of which only the owned rows are used; the loop
returns here at its sync points (the time step, the halo refresh of every
stage state and of the new state, the reduced diagnostics) and is resumed:
what a pair does and how a step runs is the serial code, only which
particles a rank holds differs (SPHinXsys keeps the loop apart from the pair
physics in the same way).

Halo width. The decomposition is kept while every particle has moved less
than skin/2 since it was made and h_max stays below h_cap. An owned particle
i then interacts only with particles j that were within S h_cap + skin of
its slab when it was made (S = kernel support in h). If the active effects
read, in the pair (i, j), quantities of j that depend on j's own neighbours
k - MUSCL gradients, renormalisation matrices, the shifted transport
velocity and interface flag - the k were within 2 S h_cap + skin; the depth
is each effect's ``halo_supports`` (physics/effects.py), and

    W = D S h_cap + skin,    D = the largest depth of the active effects (1 without any).

Wall ghosts need no exchange: the mirror image of a particle is never nearer
to a particle on the same side of a plane wall than the particle itself, so
the ghosts an owned particle needs are ghosts of local particles. So every
owned derivative is the serial one up to the order in which pairs are summed
(round-off), and the run equals the serial one within round-off
(tests/parallel/test_decomposition.py).

Per RK stage: the halo rows of the stage state are exchanged (Alltoallv over
lists fixed between decompositions), then the stage runs. Global values:
the time step (all-rank minimum, so every rank takes the same dt), the
largest speed per phase used by shifting (maximum), the probes (Shepard sums),
the interface probes (lowest particle), mass and energies (sums), the filling
ratio (minimum) and the health status.

Re-decomposition (particle migration): new cuts from an all-rank histogram
of the cut coordinate (equal particle counts per slab), each particle sent
to the owner of its slab, new halo lists; the owned particles keep their
transport velocity (the time step uses it with shifting).
"""
from __future__ import annotations

import time

import numpy as np

from sphimpact.engine.assembly import DEGENERATE, Engine, snapshot_fields
from sphimpact.engine.diagnostics import INTERRUPTED, NON_FINITE, n_record
from sphimpact.engine.neighbours import cell_order, expire
from sphimpact.engine.stepper import (AT_DT, AT_STEP, DONE, MODE_ADVANCE, MODE_RHS, NEED_DT,
                                      NEED_FORCE, NEED_HALO, NEED_RECORD, NEED_STATE)
from sphimpact.physics.effects import effect, key_value
from sphimpact.physics.kernels import SUPPORT
from sphimpact.physics.shifting import phase_speed_max

# Halo margins, in units of h_max at the decomposition: the skin (largest
# displacement allowed is half of it) and the growth of h allowed.
SKIN = 1.0
H_GROWTH = 0.05
HISTOGRAM_BINS = 4096


def slab_cuts(coord_hist, lo, hi, n_ranks):
    """Cut positions (n_ranks + 1, the first -inf, the last +inf) giving each
    slab about the same number of particles, from the all-rank histogram of
    the cut coordinate over [lo, hi]: cut k is the bin edge where the
    cumulative count first reaches k n / n_ranks."""
    edges = np.linspace(lo, hi, coord_hist.shape[0] + 1)
    cum = np.cumsum(coord_hist)
    total = cum[-1]
    cuts = np.empty(n_ranks + 1)
    cuts[0], cuts[-1] = -np.inf, np.inf
    for k in range(1, n_ranks):
        b = int(np.searchsorted(cum, k * total / n_ranks))
        cuts[k] = edges[min(b + 1, edges.shape[0] - 1)]
    return cuts


def slab_owner(coord, cuts):
    """The rank owning each coordinate (slab r: cuts[r] <= x < cuts[r+1])."""
    return np.searchsorted(cuts[1:-1], coord, side="right")


def halo_lists(coord, cuts, width, rank):
    """For each rank r: the indices (ascending) of this rank's particles within
    ``width`` of r's slab, i.e. r's halo copies from this rank (none to itself)."""
    out = []
    for r in range(cuts.shape[0] - 1):
        if r == rank:
            out.append(np.zeros(0, np.int64))
            continue
        inside = (coord >= cuts[r] - width) & (coord < cuts[r + 1] + width)
        out.append(np.nonzero(inside)[0])
    return out


def wait_without_spinning(request, poll=0.02):
    """Wait for a non-blocking MPI request with sleeps between tests (MPICH's
    blocking waits poll a core at 100 %, which a compiling rank would share)."""
    while not request.Test():
        time.sleep(poll)


def exchange_plan(comm, per_rank):
    """What ``alltoallv`` needs to send rows[:, per_rank[r]] to each rank r:
    (indices in rank order, send counts, receive counts), one Alltoall."""
    idx = np.concatenate(per_rank) if per_rank else np.zeros(0, np.int64)
    scount = np.array([len(x) for x in per_rank], np.int64)
    rcount = np.empty_like(scount)
    comm.Alltoall(scount, rcount)
    return idx, scount, rcount


def alltoallv(comm, rows, plan):
    """Send the planned columns of rows (exchange_plan) to their ranks;
    returns what is received, (nrow, n_received) in rank order."""
    from mpi4py import MPI
    idx, scount, rcount = plan
    nrow = rows.shape[0]
    send = np.ascontiguousarray(rows[:, idx].T)
    recv = np.empty((int(rcount.sum()), nrow))
    sdisp = np.concatenate(([0], np.cumsum(scount)[:-1]))
    rdisp = np.concatenate(([0], np.cumsum(rcount)[:-1]))
    comm.Alltoallv([send, (scount * nrow, sdisp * nrow), MPI.DOUBLE],
                   [recv, (rcount * nrow, rdisp * nrow), MPI.DOUBLE])
    return recv.T


class DecomposedEngine:
    """The driver interface of engine/assembly.Engine for one run over the
    ranks of ``comm``; the state ``y`` it hands out is this rank's owned +
    halo rows."""

    def __init__(self, scene, setup, comm):
        self.comm = comm
        self.rank = comm.Get_rank()
        self.size = comm.Get_size()
        self.is_root = self.rank == 0
        self.eng = eng = Engine(scene, setup, allocate=False, sync=True)
        self.setup = setup
        self.d = eng.d
        self.rows = eng.rows
        self.n_col = eng.n_col
        self.effects = eng.effects
        self.columns = eng.columns
        self.shifting = bool(eng.switches.shifting)
        # shifting's U_k, reduced over the ranks at every stage, unless the shift
        # takes the local scale (numerics.shifting_local_speed: within the halo)
        self.phase_scale = self.shifting and not key_value(scene, "numerics.shifting_local_speed")
        self.depth = max([1] + [effect(name).halo_supports for name in self.effects])
        lo, hi = setup.domain_lo, setup.domain_hi
        self.axis = int(np.argmax(np.asarray(hi) - np.asarray(lo)))  # the longest extent
        self.n_decompositions = 0
        self.halo_max = 0

    # ---------------- decomposition ----------------
    def _rows(self, y, v0, phase, gid):
        """The rows a particle carries when it migrates."""
        return np.vstack((y, v0, phase[None, :].astype(float), gid[None, :].astype(float)))

    def _decompose(self, y_own, v0_own, phase_own, gid_own, h_own):
        """New slabs, owners and halos from this rank's owned particles
        (h_own: their smoothing lengths, for the halo width)."""
        from mpi4py import MPI
        comm, d, a = self.comm, self.d, self.axis
        nr = self.eng.layout.n_rows
        coord = y_own[a]
        lo = comm.allreduce(float(coord.min()) if coord.size else np.inf, MPI.MIN)
        hi = comm.allreduce(float(coord.max()) if coord.size else -np.inf, MPI.MAX)
        hist = np.histogram(coord, HISTOGRAM_BINS, (lo, hi if hi > lo else lo + 1.0))[0]
        hist = hist.astype(np.int64)
        comm.Allreduce(MPI.IN_PLACE, hist, MPI.SUM)
        self.cuts = cuts = slab_cuts(hist, lo, hi if hi > lo else lo + 1.0, self.size)
        # migration: every particle to the owner of its slab
        owner = slab_owner(coord, cuts)
        rows = self._rows(y_own, v0_own, phase_own, gid_own)
        got = alltoallv(comm, rows, exchange_plan(
            comm, [np.nonzero(owner == r)[0] for r in range(self.size)]))
        # halo width from h_max now (all ranks: the same before and after migration)
        hmax = comm.allreduce(float(h_own.max()) if h_own.size else 0.0, MPI.MAX)
        # owned rows in cell order (memory locality, engine/neighbours.py cell_order;
        # the particle id travels in the last row, snapshots sort by it)
        got = got[:, np.argsort(got[-1], kind="stable")]   # (ties within a cell: by id)
        if got.shape[1] > 1:
            got = got[:, cell_order(np.ascontiguousarray(got[:d]), SUPPORT * hmax)]
        self.n_own = no = got.shape[1]
        self.h_cap = (1.0 + H_GROWTH) * hmax
        self.skin = SKIN * hmax
        self.width = self.depth * SUPPORT * self.h_cap + self.skin
        self.halo_plan = exchange_plan(comm, halo_lists(got[a], cuts, self.width, self.rank))
        halo = alltoallv(comm, got, self.halo_plan)
        loc = np.hstack((got, halo))
        self.y = np.ascontiguousarray(loc[:nr])
        self.gid = loc[-1].astype(np.int64)
        phase = loc[-2].astype(np.int64)
        self.eng.allocate(phase)
        self.eng.ctl.n_own[0] = no
        if self.shifting:
            self.eng.ws.v0s[:, :no] = loc[nr:nr + d, :no]
        self.x_ref = self.y[:d, :no].copy()
        self.eng.primitives(self.y)       # of the new arrays (the driver reads them)
        self.n_decompositions += 1
        self.halo_max = max(self.halo_max, self.y.shape[1] - no)

    def _v0(self):
        return self.eng.ws.v0s if self.shifting else self.eng.ws.u

    def _redecompose(self):
        """Migration; the primitives of self.y are current."""
        no, e = self.n_own, self.eng
        self._decompose(self.y[:, :no], self._v0()[:, :no], e.phase[:no], self.gid[:no],
                        e.ws.h[:no])

    def _exchange(self, y):
        """Halo rows of y from their owners (the lists of the decomposition)."""
        y[:, self.n_own:] = alltoallv(self.comm, y, self.halo_plan)

    def _phase_speed_max(self, ys):
        """ws.umax = the all-rank largest speed per phase of the state ys
        (shifting's U_k)."""
        from mpi4py import MPI
        e = self.eng
        e.primitives(ys)
        phase_speed_max(e.ws.u, e.phase, e.ws.umax)
        self.comm.Allreduce(MPI.IN_PLACE, e.ws.umax, MPI.MAX)

    def _reduce_record(self, col, pden, status, bad):
        """col (rows probe .. ie of one step) over all ranks: probe Shepard sums,
        mass, volume and pressure integral per phase and energies summed, the
        lowest interface particle;
        returns the health (status, particle id) of the first failing rank."""
        from mpi4py import MPI
        rows = self.rows
        npr, nip = rows.n_probe, rows.n_iface
        k_ip = rows.iface - rows.probe
        k_m = rows.mass - rows.probe
        k_e = rows.effect - rows.probe
        # sums: probe numerators and denominators, rows mass .. ie
        sums = np.concatenate((col[:npr], pden, col[k_m:k_e]))
        self.comm.Allreduce(MPI.IN_PLACE, sums, MPI.SUM)
        num, den = sums[:npr], sums[npr:2 * npr]
        with np.errstate(invalid="ignore", divide="ignore"):
            col[:npr] = np.where(den > 0.0, num / np.where(den > 0.0, den, 1.0), np.nan)
        col[k_m:k_e] = sums[2 * npr:]
        # the effects' columns, each by its own reduction
        ops = {"sum": MPI.SUM, "min": MPI.MIN, "max": MPI.MAX}
        for j, c in enumerate(self.columns):
            col[k_e + j] = self.comm.allreduce(float(col[k_e + j]), ops[c.reduce])
        # interface probes: the lowest particle over all ranks; health: first bad rank
        z = col[k_ip:k_m:2].copy()
        w = col[k_ip + 1:k_m:2].copy()
        bad_id = int(self.gid[bad]) if status else -1
        allp = self.comm.allgather((z, w, int(status), bad_id))
        for r in range(nip):
            zs = np.array([q[0][r] for q in allp])
            ok = np.isfinite(zs)
            if ok.any():
                best = int(np.argmin(np.where(ok, zs, np.inf)))
                col[k_ip + 2 * r] = zs[best]
                col[k_ip + 2 * r + 1] = allp[best][1][r]
        for q in allp:
            if q[2]:
                return q[2], q[3]
        return 0, -1

    def _all_ok(self, ok):
        from mpi4py import MPI
        return self.comm.allreduce(int(ok), MPI.MIN) == 1

    def _fill_min(self):
        """(min filling ratio, void-flagged particles, min filling ratio away
        from walls and the interface) over all ranks."""
        from mpi4py import MPI
        return (self.comm.allreduce(float(self.eng.ws.fillmin[0]), MPI.MIN),
                self.comm.allreduce(float(self.eng.ws.void_count[0]), MPI.SUM),
                self.comm.allreduce(float(self.eng.ws.fillbulk[0]), MPI.MIN))

    # ---------------- the driver's interface ----------------
    def domain_measure(self, times, buf=None):
        return self.eng.domain_measure(times, buf)

    @property
    def t(self):
        return self.eng.t

    @property
    def step(self):
        return self.eng.step

    @property
    def pairs(self):
        from mpi4py import MPI
        return self.comm.allreduce(self.eng.n_pairs, MPI.SUM)

    def start(self, y0):
        """Rank 0's share of the scene first, then slabs: every rank builds the
        same setup, so each takes its slab's particles directly."""
        n = y0.shape[1]
        d = self.d
        gid = np.arange(n)
        a = self.axis
        sl = np.array_split(np.argsort(y0[a], kind="stable"), self.size)[self.rank]
        sl.sort()
        v0 = np.zeros((d, sl.size))   # the stepper's initial transport velocity
        mine = y0[:, sl]
        h = snapshot_fields(mine, self.setup.phase[sl], self.eng.params.eos, self.eng.eta)["h"]
        self._decompose(mine, v0, self.setup.phase[sl], gid[sl], h)
        self._compile_on_root_first()
        return self.y

    def _compile_on_root_first(self):
        """Rank 0 compiles the stepper (or loads it from numba's on-disk
        cache) while the other ranks wait without spinning; they then load what
        rank 0 cached instead of all compiling the same code at once (N ranks
        would take N times the CPU and memory of one compile, on cores the run
        shares). Ranks whose cache directory rank 0 cannot write (a node-local
        cache on another node) compile after the wait, as before."""
        if self.size == 1:
            return
        if self.is_root:
            try:
                self.eng.local_dt(self.y)     # the first call compiles (MODE_DT: no step)
            except DEGENERATE:
                pass                          # (the driver's first dt reports it, on every rank)
        wait_without_spinning(self.comm.Ibarrier())

    def dt(self, y=None):
        from mpi4py import MPI
        return self.comm.allreduce(self.eng.local_dt(self.y), MPI.MIN)

    def record_start(self, y, buf):
        """Column 0 of buf: the all-rank probes and diagnostics of the initial state."""
        rows = self.rows
        col = np.full(n_record(rows), np.nan)
        pden = np.zeros(rows.n_probe)
        status, bad = self.eng.record_into(self.y, self.n_own, col, pden)
        self._reduce_record(col, pden, status, bad)
        buf[rows.t, 0] = 0.0
        buf[rows.dt, 0] = 0.0
        buf[rows.probe:rows.fill, 0] = col
        buf[rows.fill, 0] = np.nan
        buf[rows.void, 0] = np.nan
        buf[rows.fill_bulk, 0] = np.nan

    def warm_up(self, y, buf):
        self.eng.warm_up(self.y, buf)

    def advance(self, y, t_stop, dt_min, buf, budget=2**62, interrupted=None):
        """RK steps until t_stop: the compiled stepping loop (engine/stepper.py)
        with ctl.sync set, resumed after each of its sync points (``budget`` is
        not used); returns (status, bad particle id). ``interrupted()`` (the user
        asked to stop) is reduced over the ranks at every step, so that all of
        them stop at the same step (INTERRUPTED)."""
        from mpi4py import MPI
        comm, e = self.comm, self.eng
        rows = self.rows
        e.ctl.t_stop[0] = t_stop
        e.ctl.dt_min[0] = dt_min
        # no step budget: each rank would time itself and stop at another step;
        # the stepper returns at every step here, and Ctrl-C is reduced below
        e.ctl.budget[0] = 2**62
        while True:
            ok = True
            try:
                need = e.call(MODE_ADVANCE, self.y, buf, e._nody)
            except DEGENERATE:
                ok, need = False, DONE
            # every sync point starts with the health of every rank, so that a
            # rank whose kernel failed is never left out of a collective
            if not self._all_ok(ok):
                return NON_FINITE, -1
            ctl = e.ctl
            if need == DONE:
                return int(ctl.status[0]), int(ctl.bad[0])
            if need == NEED_DT:
                # the decomposition is kept while displacements < skin/2, h < h_cap
                no, d = self.n_own, self.d
                disp = np.sqrt(((self.y[:d, :no] - self.x_ref) ** 2).sum(axis=0)).max() if no else 0.0
                stop = 1.0 if interrupted is not None and interrupted() else 0.0
                loc = np.array([disp, e.ws.h[:no].max() if no else 0.0, -ctl.dt[0], 0.0, stop])
                loc[3] = 0.0 if np.all(np.isfinite(loc)) else 1.0   # (MPI's max of NaN: unspecified)
                comm.Allreduce(MPI.IN_PLACE, loc, MPI.MAX)
                if loc[3] > 0.0:
                    return NON_FINITE, -1
                if loc[4] > 0.0:
                    ctl.at[0] = AT_STEP      # (a later call would start the step afresh)
                    return INTERRUPTED, -1
                if loc[0] > 0.5 * self.skin or loc[1] > self.h_cap:
                    self._redecompose()
                    e.ctl.at[0] = AT_STEP   # the time step of the new arrays (same values)
                    continue
                ctl.dt[0] = -loc[2]
                ctl.at[0] = AT_DT
            elif need == NEED_HALO:
                s = int(ctl.stage[0])
                ys = self.y if s == 0 else e.ws.ystage
                if s > 0:
                    self._exchange(ys)
                if self.phase_scale:
                    self._phase_speed_max(ys)
            elif need == NEED_STATE:
                self._exchange(self.y)
            elif need == NEED_FORCE:
                # [spring_wall, structure] the wall / structure pairs of every
                # rank's owned particles
                if e.switches.spring_wall:
                    comm.Allreduce(MPI.IN_PLACE, e.params.spring.force, MPI.SUM)
                if e.switches.structure:
                    comm.Allreduce(MPI.IN_PLACE, e.params.structure.fb, MPI.SUM)
                    comm.Allreduce(MPI.IN_PLACE, e.params.structure.total, MPI.SUM)
                if e.switches.wall_panel:
                    comm.Allreduce(MPI.IN_PLACE, e.params.panel.q, MPI.SUM)
                    comm.Allreduce(MPI.IN_PLACE, e.params.panel.total, MPI.SUM)
            elif need == NEED_RECORD:
                nstep = int(ctl.step[0])
                # the step's start state
                (buf[rows.fill, nstep - 1], buf[rows.void, nstep - 1],
                 buf[rows.fill_bulk, nstep - 1]) = self._fill_min()
                col = e.ws.col
                status, bad = self._reduce_record(col, e.ws.pden, int(ctl.status[0]),
                                                  int(ctl.bad[0]))
                buf[rows.t, nstep] = ctl.t[0]
                buf[rows.dt, nstep] = ctl.dt[0]
                buf[rows.probe:rows.fill, nstep] = col
                buf[rows.fill, nstep] = np.nan
                buf[rows.void, nstep] = np.nan
                buf[rows.fill_bulk, nstep] = np.nan
                if status:
                    return status, bad

    def snapshot(self, y):
        """The fields of all particles, in particle order, on rank 0 (None elsewhere)."""
        no = self.n_own
        parts = self.comm.gather((self.gid[:no], self.y[:, :no], self.eng.phase[:no]), root=0)
        if not self.is_root:
            return None
        gid = np.concatenate([p[0] for p in parts])
        order = np.argsort(gid)
        yy = np.hstack([p[1] for p in parts])[:, order]
        phase = np.concatenate([p[2] for p in parts])[order]
        return snapshot_fields(yy, phase, self.eng.params.eos, self.eng.eta)

    def particles(self, y):
        """(ids, positions (d, n), volumes, phase ids) of every particle, on every rank."""
        no, d = self.n_own, self.d
        om = self.eng.layout.omega
        parts = self.comm.allgather((self.gid[:no], self.y[:d, :no], self.y[om, :no],
                                     self.eng.phase[:no]))
        return (np.concatenate([p[0] for p in parts]), np.hstack([p[1] for p in parts]),
                np.concatenate([p[2] for p in parts]), np.concatenate([p[3] for p in parts]))

    def set_phase(self, ids, k):
        """engine/assembly.Engine.set_phase on this rank's owned and halo rows
        (every rank calls it with the same ids)."""
        self.eng.phase[np.isin(self.gid, ids)] = k
        expire(self.eng.nl)

    def final_void(self, y):
        ok = True
        try:
            if self.shifting:
                self._phase_speed_max(self.y)
            self.eng.call(MODE_RHS, self.y, self.eng._nobuf, np.empty_like(self.y))
        except DEGENERATE:
            ok = False
        if not self._all_ok(ok):
            return np.nan, np.nan, np.nan
        return self._fill_min()

    def finish(self):
        from mpi4py import MPI
        halo = self.comm.allreduce(self.halo_max, MPI.MAX)
        return {"mpi_ranks": self.size,
                "decomposition": f"slabs along axis {self.axis}",
                "n_decompositions": self.n_decompositions,
                "halo_particles_max": int(halo)}
