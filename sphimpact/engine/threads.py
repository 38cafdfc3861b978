"""How a pair loop runs on the threads of one node (SPHinXsys style: what a
pair does is in fluxes.py / muscl.py; this module only splits and joins).

A pair loop scatters into both particles of each pair, so two threads
working on different pairs may write the same particle. ``*_threaded`` run
a serial loop on contiguous chunks of the pair range [k0, k1), one chunk per
numba thread (``prange``), each into its own copy of the outputs
(the per-thread work arrays ``tbuf``, ``tbm``, ``tbg`` of engine/state.py), which that thread zeroes first; ``reduce_*`` then add the copies in
thread order (a parallel loop over particles). The stage (engine/stepper.py) calls the
serial loop directly when one thread is used: the stepper itself is not a
parallel function (numba's parallel transform of it made every stage ~15x
slower), and a parallel region has a start-up cost. Every pair term is computed
exactly as in the serial loop; only the summation order changes, so the
result equals the serial one to round-off, and it is the same bit for bit for
a given thread count (static chunks, fixed reduction order).

The neighbour search (``build_neighbour_list_threaded``) scans contiguous
chunks of the cell-sorted points into per-chunk buffers and joins them in
chunk order: the candidate list is the serial build's, bit for bit.

Passes that write per pair or per particle only (the pair geometry, the
renormalised pair vectors, the primitive variables) need no copies:
``geometry_threaded`` counts what each chunk of candidates keeps and then
writes each chunk from its offset, so every pair lands in the slot of the
serial pass (bit for bit the same).

The thread count is numba's (``NUMBA_NUM_THREADS``, ``numba.set_num_threads``,
``sphimpact run --threads``); with one thread, or fewer than ``MIN_PAIRS``
pairs, the loop writes its outputs directly (no buffers, no reduction).
"""
import numba
import numpy as np
from numba import njit, prange

from sphimpact.engine.neighbours import (CLASSES, class_grid, count_kept, finish_list,
                                         fluid_pair_geometry, graded, grow_buffers, h_classes,
                                         other_rows, scan_other, scan_point, scan_work,
                                         sorted_points, stencil_rows)
from sphimpact.engine.state import particle_fields, primitives, primitives_rows
from sphimpact.physics.fluxes import same_phase
from sphimpact.physics.muscl import same_phase_sums_fluid
from sphimpact.physics.renormalisation import pair_vectors_fluid
from sphimpact.physics.shifting import (kernel_sums_finish, kernel_sums_pairs, kernel_sums_start,
                                        shifting_gradient_same)

MIN_PAIRS = 50000   # below this the buffers and the thread start-up cost more than they save
MIN_PARTICLES = 8000    # the same for a pass over particles (no buffers: ~30 ns per particle)


def max_threads() -> int:
    """Threads the work buffers are sized for: numba's current thread count
    (set it before building the engine; more threads later are capped)."""
    return int(numba.get_num_threads())


@njit(cache=True)
def thread_count(k0, k1, cap, nthr):
    """Threads for a pair range: 1 when short or when no buffers exist; else
    nthr (numba.get_num_threads(), passed in: it cannot be read inside a
    cached function), at most cap."""
    if k1 - k0 < MIN_PAIRS or cap < 2:
        return 1
    return min(nthr, cap)


@njit(cache=True, inline="always")
def chunk(t, nt, k0, k1):
    """Pair range [a, b) of thread t."""
    size = (k1 - k0 + nt - 1) // nt
    a = min(k1, k0 + t * size)
    return a, min(k1, a + size)


@njit(cache=True, inline="always")
def _zero(a):
    """a[...] = 0 for a C-contiguous array (the caller's thread)."""
    b = a.reshape(-1)
    for i in range(b.shape[0]):
        b[i] = 0.0


@njit(cache=True, parallel=True)
def reduce_rows(buf, nt, r0, out):
    """out[r] += sum_t buf[t, r] for rows r >= r0 (thread order)."""
    n = out.shape[1]
    for i in prange(n):
        for t in range(nt):
            for r in range(r0, out.shape[0]):
                out[r, i] += buf[t, r, i]


@njit(cache=True, parallel=True)
def reduce_particles(buf, nt, out):
    """out[i] += sum_t buf[t, i] for (n, a, b) arrays (thread order)."""
    n = out.shape[0]
    for i in prange(n):
        for t in range(nt):
            for a in range(out.shape[1]):
                for b in range(out.shape[2]):
                    out[i, a, b] += buf[t, i, a, b]


@njit(cache=True, parallel=True)
def same_phase_threaded(variant, nt, tbuf, k0, k1, pi, pj, rr, ee, av, omega, rho, u, p, c,
                        v0, phase, eos, grad, gvec, dtag):
    """fluxes.same_phase on nt threads, chunk th into the rows of tbuf[th]
    (omega, m, q rows of the packed state, engine/state.py), zeroed by its thread."""
    d = dtag.ndim
    for th in prange(nt):
        a, b = chunk(th, nt, k0, k1)
        o = tbuf[th]
        _zero(o)
        _, o_omega, o_m, o_q = particle_fields(o, d)
        same_phase(variant, a, b, pi, pj, rr, ee, av, omega, rho, u, p, c, v0, phase, eos, grad,
                   gvec, o_m, o_omega, o_q, dtag)


@njit(cache=True, parallel=True)
def sums_threaded(nt, tbm, tbg, k0, k1, pi, pj, rr, ee, ff, omega, p, u, dtag):
    """muscl.same_phase_sums_fluid on nt threads, into tbm[th], tbg[th]."""
    for th in prange(nt):
        a, b = chunk(th, nt, k0, k1)
        _zero(tbm[th])
        _zero(tbg[th])
        same_phase_sums_fluid(a, b, pi, pj, rr, ee, ff, omega, p, u, tbm[th], tbg[th], dtag)


@njit(cache=True, parallel=True)
def geometry_threaded(nt, cij, c0, c1, x, h, pi, pj, rr, ee, ff, k, dtag):
    """neighbours.fluid_pair_geometry on nt threads: each thread counts the
    pairs its chunk of the candidates [c0, c1) keeps, then writes them from
    its offset; the pairs land in the same slots as in the serial pass (so
    the result is the serial one bit for bit). Returns the next free slot."""
    d = dtag.ndim
    counts = np.zeros(nt + 1, np.int64)
    for th in prange(nt):
        a, b = chunk(th, nt, c0, c1)
        counts[th + 1] = count_kept(cij, a, b, x, h, d)
    for th in range(nt):
        counts[th + 1] += counts[th]
    for th in prange(nt):
        a, b = chunk(th, nt, c0, c1)
        fluid_pair_geometry(cij, a, b, x, h, pi, pj, rr, ee, ff, k + counts[th], dtag)
    return k + counts[nt]


@njit(cache=True, parallel=True)
def pair_vectors_threaded(nt, k0, k1, pi, pj, ee, ff, bmat, av, dtag):
    """renormalisation.pair_vectors_fluid on nt chunks (each pair writes only
    its own A_ij: no buffers)."""
    for th in prange(nt):
        a, b = chunk(th, nt, k0, k1)
        pair_vectors_fluid(a, b, pi, pj, ee, ff, bmat, av, dtag)


@njit(cache=True, parallel=True)
def shifting_threaded(nt, tbuf, k0, k1, pi, pj, rr, ee, ff, h, omega, dtag):
    """shifting.shifting_gradient_same on nt threads, chunk th into the first
    d rows of tbuf[th] (free at this point of the stage), zeroed by its thread."""
    d = dtag.ndim
    for th in prange(nt):
        a, b = chunk(th, nt, k0, k1)
        g = tbuf[th, :d]
        g[:, :] = 0.0
        shifting_gradient_same(a, b, pi, pj, rr, ee, ff, h, omega, g, dtag)


@njit(cache=True, parallel=True)
def _scan_chunks(nt, slots, qs, cell_of, cell_start, ncell, xs, hs, ts, skin, n, bi, bj, bc,
                 counts):
    """The candidate scan of neighbours.build_neighbour_list on nt chunks of
    the slots [0, slots), chunk th into row th of (bi, bj, bc) (its count in
    counts[th], -1 when the row is too short)."""
    d = xs.shape[0]
    capt = bi.shape[1]
    for th in prange(nt):
        s0, s1 = chunk(th, nt, 0, slots)
        cc, rlo, rhi, xp = scan_work(d)
        nc = 0
        for sp in range(s0, s1):
            nr, need = stencil_rows(sp, qs, cell_of, cell_start, ncell, cc, rlo, rhi)
            if nc + need > capt:
                nc = -1
                break
            nc = scan_point(sp, nr, rlo, rhi, qs, xs, hs, ts, skin, n, xp, bi[th], bj[th],
                            bc[th], nc)
        counts[th] = nc


@njit(cache=True)
def build_neighbour_list_threaded(nt, x, h, phase, gsrc, gwall, xg, skin, cap, nbuild):
    """neighbours.build_neighbour_list with the candidate scan on nt threads
    (the cell sort and the class partition stay serial). Each chunk of slots
    scans into its own buffer row of ~1.5 cap/nt entries (doubled and the scan
    repeated if a chunk runs out); the rows joined in chunk order are the serial
    scan's candidates in the serial order, so the list is the serial one bit
    for bit."""
    if graded(h):       # the search by h class
        return build_by_class_threaded(nt, x, h, phase, gsrc, gwall, xg, skin, cap, nbuild)
    n = x.shape[1]
    ng = gsrc.shape[0]
    slots = n + ng
    gph, ncell, cell_of, cell_start, qs, xs, hs, ts = sorted_points(x, h, phase, gsrc, xg, skin)
    if cap <= 0:
        cap = 8 * slots
    capt = (3 * cap) // (2 * nt) + 1024
    counts = np.empty(nt, np.int64)
    while True:
        bi = np.empty((nt, capt), np.int64)
        bj = np.empty((nt, capt), np.int64)
        bc = np.empty((nt, capt), np.int64)
        _scan_chunks(nt, slots, qs, cell_of, cell_start, ncell, xs, hs, ts, skin, n, bi, bj,
                     bc, counts)
        if counts.min() >= 0:
            break
        capt *= 2
    nc = counts.sum()
    ai = np.empty(nc, np.int64)
    aj = np.empty(nc, np.int64)
    ac = np.empty(nc, np.int64)
    k = 0
    for th in range(nt):
        c = counts[th]
        ai[k:k + c] = bi[th, :c]
        aj[k:k + c] = bj[th, :c]
        ac[k:k + c] = bc[th, :c]
        k += c
    return finish_list(x, h, gsrc, gwall, gph, skin, nbuild, ai, aj, ac, nc)


@njit(cache=True, parallel=True)
def _scan_other_chunks(nt, idk, pts, hp, tp, lo, inv_w, ncell, cell_start, qs, xs, hs, ts,
                       skin, n, bi, bj, bc, counts):
    """The cross-class scan of neighbours.build_by_class (the points idk of a
    finer class on a coarser class's grid) on nt chunks of idk, as
    _scan_chunks."""
    d = xs.shape[0]
    capt = bi.shape[1]
    for th in prange(nt):
        s0, s1 = chunk(th, nt, 0, idk.shape[0])
        cc, rlo, rhi, xp = scan_work(d)
        nc = 0
        for kk in range(s0, s1):
            qp = idk[kk]
            nr, need = other_rows(qp, pts, lo, inv_w, ncell, cell_start, cc, rlo, rhi)
            if nc + need > capt:
                nc = -1
                break
            nc = scan_other(qp, pts, hp, tp, nr, rlo, rhi, qs, xs, hs, ts, skin, n, xp,
                            bi[th], bj[th], bc[th], nc)
        counts[th] = nc


@njit(cache=True)
def _append_rows(ai, aj, ac, k, bi, bj, bc, counts, nt):
    """The chunk rows of one scan appended in chunk order at k (ai.. grown as
    needed); returns (ai, aj, ac, new k)."""
    ai, aj, ac = grow_buffers(ai, aj, ac, k, counts[:nt].sum())
    for th in range(nt):
        c = counts[th]
        ai[k:k + c] = bi[th, :c]
        aj[k:k + c] = bj[th, :c]
        ac[k:k + c] = bc[th, :c]
        k += c
    return ai, aj, ac, k


@njit(cache=True)
def build_by_class_threaded(nt, x, h, phase, gsrc, gwall, xg, skin, cap, nbuild):
    """neighbours.build_by_class with each class pair's scan on nt threads
    (the class grids and the join stay serial): each scan's chunks joined in
    chunk order, the scans in the serial order, so the list is the serial
    one bit for bit."""
    n = x.shape[1]
    npt = n + gsrc.shape[0]
    gph, pts, hp, tp, ids, count, hcls = h_classes(x, h, phase, gsrc, xg, skin)
    if cap <= 0:
        cap = 8 * npt
    capt = (3 * cap) // (2 * nt) + 1024
    counts = np.empty(nt, np.int64)
    ai = np.empty(cap + 16, np.int64)
    aj = np.empty(cap + 16, np.int64)
    ac = np.empty(cap + 16, np.int64)
    k = 0
    bi = np.empty((nt, capt), np.int64)
    bj = np.empty((nt, capt), np.int64)
    bc = np.empty((nt, capt), np.int64)
    for l in range(CLASSES):
        if count[l] == 0:
            continue
        lo, inv_w, ncell, cell_of, cell_start, qs, xs, hs, ts = class_grid(
            pts, hp, tp, ids[l], 2.0 * hcls[l] + skin, npt)
        while True:
            _scan_chunks(nt, count[l], qs, cell_of, cell_start, ncell, xs, hs, ts, skin, n,
                         bi, bj, bc, counts)
            if counts.min() >= 0:
                break
            capt *= 2
            bi = np.empty((nt, capt), np.int64)
            bj = np.empty((nt, capt), np.int64)
            bc = np.empty((nt, capt), np.int64)
        ai, aj, ac, k = _append_rows(ai, aj, ac, k, bi, bj, bc, counts, nt)
        for kc in range(l):
            if count[kc] == 0:
                continue
            lo, inv_w, ncell, cell_of, cell_start, qs, xs, hs, ts = class_grid(
                pts, hp, tp, ids[l], hcls[kc] + hcls[l] + skin, npt)
            while True:
                _scan_other_chunks(nt, ids[kc], pts, hp, tp, lo, inv_w, ncell, cell_start,
                                   qs, xs, hs, ts, skin, n, bi, bj, bc, counts)
                if counts.min() >= 0:
                    break
                capt *= 2
                bi = np.empty((nt, capt), np.int64)
                bj = np.empty((nt, capt), np.int64)
                bc = np.empty((nt, capt), np.int64)
            ai, aj, ac, k = _append_rows(ai, aj, ac, k, bi, bj, bc, counts, nt)
    return finish_list(x, h, gsrc, gwall, gph, skin, nbuild, ai, aj, ac, k)


@njit(cache=True, parallel=True)
def kernel_sums_threaded(nt, tbuf, k_s, k_w, k_m, pi, pj, rr, ff, h, omega, gh, gomega, out,
                         divr, near, n_min, dtag):
    """shifting.kernel_sums with its same-phase pairs [0, k_s) on nt threads,
    chunk th into rows 0 (C_i) and 1 (div r_i) of tbuf[th] (free at this point
    of the stage), added in thread order; the rest as there."""
    for th in prange(nt):
        a, b = chunk(th, nt, 0, k_s)
        o = tbuf[th]
        o[0, :] = 0.0
        o[1, :] = 0.0
        kernel_sums_pairs(a, b, pi, pj, rr, ff, h, omega, o[0], o[1], dtag)
    kernel_sums_start(h, omega, out, divr, near, dtag)
    for i in prange(out.shape[0]):
        for t in range(nt):
            out[i] += tbuf[t, 0, i]
            divr[i] += tbuf[t, 1, i]
    return kernel_sums_finish(k_s, k_w, k_m, pi, pj, rr, ff, h, omega, gh, gomega, out, divr,
                              near, n_min, dtag)


@njit(cache=True, parallel=True)
def _primitives_chunks(nt, y, phase, eos, eta, rho, u, p, c, h):
    n = y.shape[1]
    for th in prange(nt):
        a, b = chunk(th, nt, 0, n)
        primitives_rows(y, phase, eos, eta, rho, u, p, c, h, a, b)


@njit(cache=True)
def primitives_on(nthr, y, phase, eos, eta, rho, u, p, c, h):
    """state.primitives, on nthr threads over contiguous chunks of the particles
    when there are at least MIN_PARTICLES (each particle's own: the serial
    result bit for bit)."""
    if nthr < 2 or y.shape[1] < MIN_PARTICLES:
        primitives(y, phase, eos, eta, rho, u, p, c, h)
    else:
        _primitives_chunks(nthr, y, phase, eos, eta, rho, u, p, c, h)
