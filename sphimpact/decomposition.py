"""One run over several MPI ranks: slab domain decomposition with halos.

``mpiexec -n N sphimpact run SCENE`` (and ``sweep --ranks-per-run N``) hand
the engine's driver (engine.simulate) a ``DecomposedEngine`` instead of an
``Engine``. Each rank owns the particles whose coordinate along the cut axis
lies in its slab [cut_r, cut_r+1) and keeps behind them copies of the other
ranks' particles within the halo width W of its slab (the halo). A stage is
the serial stage code (rhs.stepper in MODE_RHS) on owned + halo particles, of
which only the owned rows of the derivative are used: what a pair does is
the serial code, only which particles a rank holds differs (SPHinXsys keeps
the loop apart from the pair physics in the same way).

Halo width. The decomposition is kept while every particle has moved less
than skin/2 since it was made and h_max stays below h_cap. An owned particle
i then interacts only with particles j that were within S h_cap + skin of
its slab when it was made (S = kernel support in h), and the neighbours k
of such a j - whose states enter j's MUSCL gradient, renormalisation matrix,
transport velocity and interface flag, all used in the pair (i, j) - were
within

    W = 2 S h_cap + skin.

Wall ghosts need no exchange: the mirror image of a particle is never nearer
to a particle on the same side of a plane wall than the particle itself, so
the ghosts an owned particle needs are ghosts of local particles. So every
owned derivative is the serial one up to the order in which pairs are summed
(round-off), and the run equals the serial one within round-off
(tests/test_decomposition.py).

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

import numpy as np

from .diagnostics import DT_COLLAPSE, NON_FINITE, record
from .engine import Engine, snapshot_fields
from .integrator import rk_update, stage_state, time_step
from .kernels import SUPPORT
from .rhs import MODE_RHS, SW_SHIFTING, WS_FILL, WS_KS, WS_V0, WS_YSTAGE
from .shifting import phase_speed_max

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
    """The driver interface of engine.Engine (start, dt, record, warm_up,
    advance, snapshot, final_filling, finish) for one run over the ranks of
    ``comm``; the state ``y`` it hands out is this rank's owned + halo rows."""

    def __init__(self, scene, setup, comm):
        self.comm = comm
        self.rank = comm.Get_rank()
        self.size = comm.Get_size()
        self.is_root = self.rank == 0
        self.eng = Engine(scene, setup, allocate=False)
        self.setup = setup
        self.d = self.eng.d
        self.n_col = self.eng.n_col
        self.effects = self.eng.effects
        self.shifting = bool(self.eng.switches[SW_SHIFTING])
        lo, hi = setup.domain_lo, setup.domain_hi
        self.axis = int(np.argmax(np.asarray(hi) - np.asarray(lo)))  # the longest extent
        self.n_decompositions = 0
        self.halo_max = 0
        self.n_pairs = 0

    # ---------------- decomposition ----------------
    def _rows(self, y, v0, phase, gid):
        """The rows a particle carries when it migrates."""
        return np.vstack((y, v0, phase[None, :].astype(float), gid[None, :].astype(float)))

    def _decompose(self, y_own, v0_own, phase_own, gid_own, h_own):
        """New slabs, owners and halos from this rank's owned particles
        (h_own: their smoothing lengths, for the halo width)."""
        from mpi4py import MPI
        comm, d, a = self.comm, self.d, self.axis
        nr = 2 * d + 2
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
        order = np.argsort(got[-1], kind="stable")        # owned rows by particle id
        got = got[:, order]
        self.n_own = no = got.shape[1]
        # halo width from h_max now (all ranks: the same before and after migration)
        hmax = comm.allreduce(float(h_own.max()) if h_own.size else 0.0, MPI.MAX)
        self.h_cap = (1.0 + H_GROWTH) * hmax
        self.skin = SKIN * hmax
        self.width = 2.0 * SUPPORT * self.h_cap + self.skin
        self.halo_plan = exchange_plan(comm, halo_lists(got[a], cuts, self.width, self.rank))
        halo = alltoallv(comm, got, self.halo_plan)
        loc = np.hstack((got, halo))
        self.y = np.ascontiguousarray(loc[:nr])
        self.gid = loc[-1].astype(np.int64)
        phase = loc[-2].astype(np.int64)
        self.eng.allocate(phase)
        if self.shifting:
            self.eng.ws[WS_V0][:, :no] = loc[nr:nr + d, :no]
        self.x_ref = self.y[:d, :no].copy()
        self.eng.primitives(self.y)       # of the new arrays (the driver reads them)
        self.n_decompositions += 1
        self.halo_max = max(self.halo_max, self.y.shape[1] - no)

    def _v0(self):
        return self.eng.ws[WS_V0] if self.shifting else self.eng.u

    def _redecompose(self):
        """Migration; the primitives of self.y are current."""
        no, e = self.n_own, self.eng
        self._decompose(self.y[:, :no], self._v0()[:, :no], e.phase[:no], self.gid[:no], e.h[:no])

    def _exchange(self, y):
        """Halo rows of y from their owners (the lists of the decomposition)."""
        y[:, self.n_own:] = alltoallv(self.comm, y, self.halo_plan)

    # ---------------- the driver's interface ----------------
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
        h = snapshot_fields(mine, self.setup.phase[sl], self.setup.eos, self.eng.eta)["h"]
        self._decompose(mine, v0, self.setup.phase[sl], gid[sl], h)
        return self.y

    def _owned_dt(self, v0):
        """This rank's time step (integrator.time_step over the owned particles,
        primitives current, transport velocity v0)."""
        e, no = self.eng, self.n_own
        return time_step(e.h[:no], e.c[:no], np.ascontiguousarray(e.u[:, :no]),
                         np.ascontiguousarray(v0[:, :no]), e.cfl, e.grav)

    def dt(self, y=None):
        from mpi4py import MPI
        self.eng.primitives(self.y)
        return self.comm.allreduce(self._owned_dt(self.eng.u), MPI.MIN)

    def record(self, y, col):
        """col = the all-rank probes and diagnostics of the current state;
        returns (status, particle id) as engine.Engine.record."""
        from mpi4py import MPI
        e, no, su = self.eng, self.n_own, self.setup
        e.primitives(self.y)
        npr = e.probe_pts.shape[0]
        nip = e.iprobe.shape[0]
        pden = np.zeros(npr)
        yo = np.ascontiguousarray(self.y[:, :no])
        status, bad = record(yo, e.phase[:no], su.eos, e.rho[:no], e.p[:no], e.h[:no], e.grav,
                             e.probe_pts, e.iprobe, su.domain_lo, su.domain_hi, col, pden)
        k_ip = npr
        k_m = npr + 2 * nip
        # sums: probe numerators and denominators, mass per phase, energies
        sums = np.concatenate((col[:npr], pden, col[k_m:]))
        self.comm.Allreduce(MPI.IN_PLACE, sums, MPI.SUM)
        num, den = sums[:npr], sums[npr:2 * npr]
        with np.errstate(invalid="ignore", divide="ignore"):
            col[:npr] = np.where(den > 0.0, num / np.where(den > 0.0, den, 1.0), np.nan)
        col[k_m:] = sums[2 * npr:]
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

    def _stage(self, ys, out, s):
        """out = L(ys) on this rank's particles (owned rows exact); s: RK stage.
        Returns False on every rank when a compiled kernel met a degenerate
        state on any rank (as engine.Engine.advance: an unstable run; no rank
        is left waiting in a collective)."""
        from mpi4py import MPI
        e = self.eng
        umax = None
        if self.shifting:
            e.primitives(ys)
            umax = np.zeros(self.setup.eos.shape[0])
            phase_speed_max(e.u, e.phase, umax)
            self.comm.Allreduce(MPI.IN_PLACE, umax, MPI.MAX)
        ok = 1
        try:
            res = e._call(MODE_RHS, ys, 0.0, 0.0, 0.0, 0.0, e._nobuf, s, out, umax)
            self.n_pairs = int(res[4])
        except (ZeroDivisionError, ValueError, IndexError, FloatingPointError):
            ok = 0
        return self.comm.allreduce(ok, MPI.MIN) == 1

    def _filling(self):
        from mpi4py import MPI
        fill = self.eng.ws[WS_FILL][:self.n_own]
        return self.comm.allreduce(float(fill.min()) if fill.size else np.inf, MPI.MIN)

    def warm_up(self, y, t_end, buf):
        ks = self.eng.ws[WS_KS]
        self._stage(self.y, ks[0], 0)

    def advance(self, y, t, t_end, t_stop, dt_min, buf, nstep):
        """RK steps until t_stop, as the compiled stepper's MODE_ADVANCE (rhs.py)
        with the stage state exchanged between the ranks; returns (t, nstep,
        status, bad particle id, pairs evaluated over all ranks)."""
        from mpi4py import MPI
        comm = self.comm
        cap = buf.shape[1]
        status, bad = 0, -1
        nstage = self.eng.rk_b.shape[0]
        col = np.empty(self.n_col - 3)
        self.eng.primitives(self.y)   # then kept current by record() and _decompose()
        while t < t_stop and t < t_end * (1.0 - 1e-12) and nstep + 1 < cap:
            e, no, d = self.eng, self.n_own, self.d
            # the decomposition is kept while displacements < skin/2, h < h_cap
            disp = np.sqrt(((self.y[:d, :no] - self.x_ref) ** 2).sum(axis=0)).max() if no else 0.0
            loc = np.array([disp, e.h[:no].max() if no else 0.0, -self._owned_dt(self._v0()), 0.0])
            loc[3] = 0.0 if np.all(np.isfinite(loc)) else 1.0   # (MPI's max of NaN: unspecified)
            comm.Allreduce(MPI.IN_PLACE, loc, MPI.MAX)
            if loc[3] > 0.0:
                status = NON_FINITE
                break
            if loc[0] > 0.5 * self.skin or loc[1] > self.h_cap:
                self._redecompose()
                continue            # the time step of the new arrays (same values)
            dt = -loc[2]
            if dt < dt_min:
                status = DT_COLLAPSE
                break
            if t + dt > t_end:
                dt = t_end - t
            ws = self.eng.ws
            ks, ystage = ws[WS_KS], ws[WS_YSTAGE]
            for s in range(nstage):
                ys = self.y
                if s > 0:
                    stage_state(self.y, ks, self.eng.rk_a, s, dt, ystage)
                    self._exchange(ystage)
                    ys = ystage
                if not self._stage(ys, ks[s], s):
                    status = NON_FINITE
                    break
                if s == 0:
                    buf[buf.shape[0] - 1, nstep] = self._filling()
            if status:
                break
            rk_update(self.y, ks, self.eng.rk_b, dt)
            self._exchange(self.y)
            t += dt
            nstep += 1
            status, bad = self.record(self.y, col)      # (the primitives of the new y)
            buf[0, nstep] = t
            buf[1, nstep] = dt
            buf[2:-1, nstep] = col
            buf[-1, nstep] = np.nan
            if status:
                break
        npairs = comm.allreduce(self.n_pairs, MPI.SUM)
        return t, nstep, status, bad, npairs

    def snapshot(self, y):
        """The fields of all particles, in particle order, on rank 0 (None elsewhere)."""
        no = self.n_own
        parts = self.comm.gather((self.gid[:no], self.y[:, :no]), root=0)
        if not self.is_root:
            return None
        gid = np.concatenate([p[0] for p in parts])
        yy = np.hstack([p[1] for p in parts])[:, np.argsort(gid)]
        return snapshot_fields(yy, self.setup.phase, self.setup.eos, self.eng.eta)

    def final_filling(self, y):
        self._stage(self.y, self.eng.ws[WS_KS][0], 0)
        return self._filling()

    def finish(self):
        from mpi4py import MPI
        halo = self.comm.allreduce(self.halo_max, MPI.MAX)
        return {"mpi_ranks": self.size,
                "decomposition": f"slabs along axis {self.axis}",
                "n_decompositions": self.n_decompositions,
                "halo_particles_max": int(halo)}
