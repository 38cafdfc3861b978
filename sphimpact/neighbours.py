"""Which pairs interact: cell-linked neighbour search and pair classes.

Dimension-generic (d = 1, 2, 3). Particles 0..n_real-1 are fluid particles;
indices >= n_real are wall ghosts (mirror particles, see walls.py). A pair
(i, j) has i < j and |x_i - x_j| < 2 h_ij with h_ij = (h_i + h_j)/2;
ghost-ghost pairs are never formed. For each pair the search also stores its
geometry: r_ij, the unit vector e_ij = (x_j - x_i)/r_ij and F_ij = -W'(r_ij)
(so grad_i W_ij = F_ij e_ij, and grad_j W_ji = -F_ij e_ij).

Pair classes (SPHinXsys "inner / contact" relations):
    SAME  both fluid, same phase        -> Riemann flux with mass exchange
    MIXED both fluid, different phases  -> interface flux (no mass flux)
    WALL  fluid with a wall ghost       -> wall flux (no mass flux)
"""
import numpy as np
from numba import njit

from .kernels import SUPPORT, kernel_dwdr

SAME, MIXED, WALL = 0, 1, 2


@njit(cache=True)
def _cell_index(x, i, lo, inv_cs, ncell, d):
    idx = 0
    stride = 1
    for a in range(d):
        ca = int((x[a, i] - lo[a]) * inv_cs)
        if ca >= ncell[a]:
            ca = ncell[a] - 1
        idx += ca * stride
        stride *= ncell[a]
    return idx


@njit(cache=True)
def _scan(x, h, n_real, d, order, cell_start, cell_end, cell_of, lo, inv_cs, ncell,
          count_only, counts, offsets, pi, pj, rr, ee, ff):
    """Visit each particle's 3^d neighbouring cells; count pairs per particle
    (count_only) or write them at offsets[i]."""
    n = x.shape[1]
    nstencil = 3 ** d
    cc = np.empty(d, np.int64)
    for i in range(n):
        # decompose own cell index
        rem = cell_of[i]
        for a in range(d):
            cc[a] = rem % ncell[a]
            rem //= ncell[a]
        k = offsets[i] if not count_only else 0
        ni = 0
        for s in range(nstencil):
            t = s
            idx = 0
            stride = 1
            ok = True
            for a in range(d):
                ca = cc[a] + (t % 3) - 1
                t //= 3
                if ca < 0 or ca >= ncell[a]:
                    ok = False
                    break
                idx += ca * stride
                stride *= ncell[a]
            if not ok:
                continue
            for slot in range(cell_start[idx], cell_end[idx]):
                j = order[slot]
                if j <= i:
                    continue
                if i >= n_real and j >= n_real:
                    continue
                r2 = 0.0
                for a in range(d):
                    dxa = x[a, j] - x[a, i]
                    r2 += dxa * dxa
                hij = 0.5 * (h[i] + h[j])
                rc = SUPPORT * hij
                if r2 >= rc * rc or r2 == 0.0:
                    continue
                if count_only:
                    ni += 1
                else:
                    r = np.sqrt(r2)
                    pi[k] = i
                    pj[k] = j
                    rr[k] = r
                    for a in range(d):
                        ee[a, k] = (x[a, j] - x[a, i]) / r
                    ff[k] = kernel_dwdr(r, hij, d)
                    k += 1
        if count_only:
            counts[i] = ni


@njit(cache=True)
def find_pairs(x, h, n_real):
    """All interacting pairs of the particle set (x: (d, n), h: (n,)).

    Returns (pi, pj, r, e, F) with e of shape (d, n_pairs)."""
    d = x.shape[0]
    n = x.shape[1]
    hmax = 0.0
    for i in range(n):
        if h[i] > hmax:
            hmax = h[i]
    cs = SUPPORT * hmax
    lo = np.empty(d)
    ncell = np.empty(d, np.int64)
    for a in range(d):
        lo[a] = x[a].min() - 1e-12
        ncell[a] = int((x[a].max() - lo[a]) / cs) + 1
    inv_cs = 1.0 / cs
    total = 1
    for a in range(d):
        total *= ncell[a]
    cell_of = np.empty(n, np.int64)
    for i in range(n):
        cell_of[i] = _cell_index(x, i, lo, inv_cs, ncell, d)
    order = np.argsort(cell_of, kind="mergesort")
    cell_start = np.zeros(total, np.int64)
    cell_end = np.zeros(total, np.int64)
    for slot in range(n):
        c = cell_of[order[slot]]
        if slot == 0 or cell_of[order[slot - 1]] != c:
            cell_start[c] = slot
        cell_end[c] = slot + 1
    counts = np.zeros(n, np.int64)
    offsets = np.zeros(n, np.int64)
    dummy_i = np.empty(0, np.int64)
    dummy_f = np.empty(0)
    dummy_e = np.empty((d, 0))
    _scan(x, h, n_real, d, order, cell_start, cell_end, cell_of, lo, inv_cs, ncell,
          True, counts, offsets, dummy_i, dummy_i, dummy_f, dummy_e, dummy_f)
    npairs = 0
    for i in range(n):
        offsets[i] = npairs
        npairs += counts[i]
    pi = np.empty(npairs, np.int64)
    pj = np.empty(npairs, np.int64)
    rr = np.empty(npairs)
    ee = np.empty((d, npairs))
    ff = np.empty(npairs)
    _scan(x, h, n_real, d, order, cell_start, cell_end, cell_of, lo, inv_cs, ncell,
          False, counts, offsets, pi, pj, rr, ee, ff)
    return pi, pj, rr, ee, ff


@njit(cache=True)
def classify_pairs(pi, pj, phase, n_real):
    """Pair class per pair (SAME, MIXED or WALL); phase covers ghosts too."""
    npairs = pi.shape[0]
    cls = np.empty(npairs, np.int8)
    for k in range(npairs):
        i = pi[k]
        j = pj[k]
        if j >= n_real:
            cls[k] = WALL
        elif phase[i] == phase[j]:
            cls[k] = SAME
        else:
            cls[k] = MIXED
    return cls


@njit(cache=True)
def pair_class_lists(cls):
    """Index lists of the pairs of each class (stable order)."""
    n = cls.shape[0]
    counts = np.zeros(3, np.int64)
    for k in range(n):
        counts[cls[k]] += 1
    same = np.empty(counts[SAME], np.int64)
    mixed = np.empty(counts[MIXED], np.int64)
    wall = np.empty(counts[WALL], np.int64)
    a = 0
    b = 0
    w = 0
    for k in range(n):
        c = cls[k]
        if c == SAME:
            same[a] = k
            a += 1
        elif c == MIXED:
            mixed[b] = k
            b += 1
        else:
            wall[w] = k
            w += 1
    return same, mixed, wall
