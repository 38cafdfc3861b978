"""Which pairs interact: a Verlet list built on a cell grid, and pair classes.

Dimension-generic (d = 1, 2, 3). A pair (i, j) interacts when
0 < |x_i - x_j| < 2 h_ij with h_ij = (h_i + h_j)/2. For each interacting pair
the stage stores its geometry: r_ij, the unit vector e_ij = (x_j - x_i)/r_ij
and F_ij = -W'(r_ij) (so grad_i W_ij = F_ij e_ij, and grad_j W_ji = -F_ij e_ij).

Verlet list. The cell search is not run every stage: it lists the
*candidate* pairs with |x_i - x_j| < h_i + h_j + skin (fluid-fluid pairs i < j,
and every fluid particle with every wall ghost; ghost-ghost pairs are never
formed), and each stage keeps the candidates that are inside the support,
computing r, e and F for those only (``fluid_pair_geometry``,
``wall_pair_geometry``). The list stays exact (it holds every interacting pair)
as long as

    2 (max_i |x_i - x_i^build| + max_i (h_i - h_i^build)^+) < skin,

since a pair outside the list was at least h_i + h_j + skin apart at the build,
and each particle moved and grew by at most those bounds (a ghost moves as its
source, plus twice the displacement of a moving wall since the build, which
``drift`` adds: physics/wall_motion.py). ``verlet_check`` tests this every
stage; the list is rebuilt
(``build_neighbour_state``) when it fails. The stage result is therefore the
same as with a fresh search (same pairs, same r, e, F), only the order in
which pairs are summed can differ (round-off).

Pair classes (SPHinXsys "inner / contact" relations), stored as contiguous
ranges of the candidate and of the stage pair arrays, in this order:
    SAME   both fluid, same phase            -> Riemann flux with mass exchange
    WALL   fluid with a wall ghost (its ghost of the same phase first, then of
           the other phase)                  -> wall flux (no mass flux)
    MIXED  both fluid, different phases      -> interface flux (no mass flux)
so that "same phase" (SAME + same-phase WALL, for MUSCL gradients), "wall"
and "all" sums are single ranges.

Neighbour list: a :data:`~sphimpact.engine.state.NeighbourList` (named
arrays, engine/state.py) held by the engine between calls: the candidates by
class, the ghosts, and the stage pair and ghost-state arrays.
"""
import numpy as np
from numba import njit

from sphimpact.engine.state import NeighbourList, dim_tag
from sphimpact.physics.kernels import SUPPORT, kernel_dwdr_ih

# Pair classes of flat pair lists (classify_pairs).
SAME, MIXED, WALL = 0, 1, 2
# Candidate classes of the Verlet list, in storage order: class c is
# cand[:, bounds[c]:bounds[c + 1]].
C_SAME, C_WALL_SAME, C_WALL_OTHER, C_MIXED = 0, 1, 2, 3

# Verlet skin in units of the smallest smoothing length at the build.
VERLET_SKIN = 0.4

# ---------------------------------------------------------------------------
# Cell grid and candidate search
# ---------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _distance2(x, i, xj, jj, d):
    """|x_j - x_i|^2 with j's position at xj[:, jj]."""
    r2 = 0.0
    for a in range(d):
        dxa = xj[a, jj] - x[a, i]
        r2 += dxa * dxa
    return r2


@njit(cache=True, inline="always")
def _outside(r2, hij):
    """The pair is not kept: r >= 2 h_ij, or r = 0 (a NaN distance is kept:
    the state is failing and the health check reports it)."""
    rc = SUPPORT * hij
    return r2 >= rc * rc or r2 == 0.0


@njit(cache=True, inline="always")
def _keep_pair(i, j, x, h_i, xj, hj, jj, pi, pj, rr, ee, ff, k, d):
    """Write pair (i, j) at slot k if 0 < r < 2 h_ij (j's position is xj[:, jj]);
    return the next free slot."""
    r2 = _distance2(x, i, xj, jj, d)
    hij = 0.5 * (h_i + hj)
    if _outside(r2, hij):
        return k
    r = np.sqrt(r2)
    inv = 1.0 / (r * hij)       # one division for 1/r and 1/h_ij
    ir = hij * inv
    pi[k] = i
    pj[k] = j
    rr[k] = r
    for a in range(d):
        ee[a, k] = (xj[a, jj] - x[a, i]) * ir
    ff[k] = kernel_dwdr_ih(r, r * inv, d)
    return k + 1


@njit(cache=True)
def count_kept(cij, c0, c1, x, h, d):
    """How many of the fluid-fluid candidates [c0, c1) are inside the support
    (the test of _keep_pair, for the threaded pass of engine/threads.py)."""
    nk = 0
    for c in range(c0, c1):
        i = cij[0, c]
        j = cij[1, c]
        if not _outside(_distance2(x, i, x, j, d), 0.5 * (h[i] + h[j])):
            nk += 1
    return nk


@njit(cache=True)
def fluid_pair_geometry(cij, c0, c1, x, h, pi, pj, rr, ee, ff, k, dtag):
    """Keep the fluid-fluid candidates [c0, c1) inside the support,
    0 < r < 2 h_ij; write (i, j, r, e, F) from slot k on; return the next slot."""
    d = dtag.ndim   # dtag: an array of ndim d, so that d is a compile-time constant
    for c in range(c0, c1):
        i = cij[0, c]
        j = cij[1, c]
        k = _keep_pair(i, j, x, h[i], x, h[j], j, pi, pj, rr, ee, ff, k, d)
    return k


@njit(cache=True)
def wall_pair_geometry(cij, c0, c1, x, h, xg, hg, gact, pi, pj, rr, ee, ff, k, dtag):
    """The same for fluid-ghost candidates (j = ghost index), active ghosts only."""
    d = dtag.ndim   # dtag: an array of ndim d, so that d is a compile-time constant
    for c in range(c0, c1):
        i = cij[0, c]
        g = cij[1, c]
        if gact[g] != 0:
            k = _keep_pair(i, g, x, h[i], xg, hg[g], g, pi, pj, rr, ee, ff, k, d)
    return k


# ---------------------------------------------------------------------------
# Neighbour state: build and validity
# ---------------------------------------------------------------------------

def expire(nl) -> None:
    """Make the Verlet list fail its next check (verlet_check), so that the
    next stage rebuilds it: for a driver that changed what the list depends on
    (particles relabelled into another phase, rows moved). The build positions
    become infinite: an infinite displacement exceeds any skin."""
    nl.x_build[:] = np.inf


@njit(cache=True)
def verlet_check(x, h, nl, drift):
    """(list still exact, h_min, h_max) for the stage positions x and lengths h;
    ``drift``: the largest displacement of a moving wall since the build (0:
    fixed walls)."""
    xb, hb, vf = nl.x_build, nl.h_build, nl.skin
    d = x.shape[0]
    n = x.shape[1]
    hmax = 0.0
    hmin = np.inf
    for i in range(n):
        if h[i] > hmax:
            hmax = h[i]
        if h[i] < hmin:
            hmin = h[i]
    if nl.builds[0] == 0 or xb.shape[1] != n:
        return False, hmin, hmax
    dx2 = 0.0
    dh = 0.0
    for i in range(n):
        s = 0.0
        for a in range(d):
            t = x[a, i] - xb[a, i]
            s += t * t
        if s > dx2:
            dx2 = s
        g = h[i] - hb[i]
        if g > dh:
            dh = g
    ok = 2.0 * (np.sqrt(dx2) + dh + drift) < 0.999 * vf[0]
    return ok, hmin, hmax


@njit(cache=True)
def cell_grid(x, xg, cs):
    """The cell grid over the points x (d, n) and xg (d, ng): cells of width
    >= cs over the bounding box of the finite coordinates, at most
    ~(8 (n + ng) + 64)^(1/d) per axis (a particle far away, e.g. escaping,
    makes cells wider, never a huge grid). Returns (lo, 1/width, cells) per axis."""
    d = x.shape[0]
    n = x.shape[1]
    ng = xg.shape[1]
    lo = np.empty(d)
    ncell = np.empty(d, np.int64)
    inv_w = np.empty(d)
    max_axis = int((8.0 * (n + ng) + 64.0) ** (1.0 / d)) + 1
    for a in range(d):
        mn = np.inf
        mx = -np.inf
        for i in range(n):
            if x[a, i] < mn:
                mn = x[a, i]
            if x[a, i] > mx:
                mx = x[a, i]
        for g in range(ng):
            if xg[a, g] < mn:
                mn = xg[a, g]
            if xg[a, g] > mx:
                mx = xg[a, g]
        if not (mn <= mx and mx - mn < np.inf):
            mn = 0.0
            mx = 0.0
        lo[a] = mn - 1e-12
        ext = mx - lo[a]
        w = cs
        if ext / cs >= max_axis - 1:
            w = ext / (max_axis - 1)
        inv_w[a] = 1.0 / w
        ncell[a] = int(ext * inv_w[a]) + 1
    return lo, inv_w, ncell


@njit(cache=True)
def cell_sort(x, xg, lo, inv_w, ncell):
    """Counting sort of the points (x, then xg as points n..) by cell of the
    grid (cell_grid; axis 0 fastest; a non-finite coordinate goes to cell 0):
    (cell of each point, start slot of each cell (cells + 1), the points in
    slot order). Stable: the points of one cell keep their index order."""
    d = x.shape[0]
    n = x.shape[1]
    nt = n + xg.shape[1]
    total = 1
    for a in range(d):
        total *= ncell[a]
    cell_of = np.empty(nt, np.int64)
    cell_start = np.zeros(total + 1, np.int64)
    for q in range(nt):
        idx = 0
        stride = 1
        for a in range(d):
            xa = x[a, q] if q < n else xg[a, q - n]
            t = (xa - lo[a]) * inv_w[a]
            if t >= 0.0 and t < ncell[a]:
                ca = int(t)
            elif t >= ncell[a]:
                ca = ncell[a] - 1
            else:
                ca = 0                               # (NaN)
            idx += ca * stride
            stride *= ncell[a]
        cell_of[q] = idx
        cell_start[idx + 1] += 1
    for cidx in range(total):
        cell_start[cidx + 1] += cell_start[cidx]
    fill = cell_start[:total].copy()
    qs = np.empty(nt, np.int64)
    for q in range(nt):
        cidx = cell_of[q]
        qs[fill[cidx]] = q
        fill[cidx] += 1
    return cell_of, cell_start, qs


@njit(cache=True)
def ghost_props(x, h, phase, gsrc, skin):
    """h and phase of each ghost (its source's), and the cell size of the
    search, 2 h_max + skin."""
    n = x.shape[1]
    ng = gsrc.shape[0]
    hg = np.empty(ng)
    gph = np.empty(ng, np.int64)
    for g in range(ng):
        hg[g] = h[gsrc[g]]
        gph[g] = phase[gsrc[g]]
    hmax = 0.0
    for i in range(n):
        if h[i] > hmax:
            hmax = h[i]
    for g in range(ng):
        if hg[g] > hmax:
            hmax = hg[g]
    return hg, gph, 2.0 * hmax + skin     # cell size >= every pair cut-off h_i + h_j + skin


@njit(cache=True)
def sorted_points(x, h, phase, gsrc, xg, skin):
    """The points of a build (fluid x, then the ghosts xg) sorted by cell of
    the search grid (cell size 2 h_max + skin): (phase of each ghost, cells per
    axis, cell of each point, start slot of each cell, the points in slot order,
    and their coordinates, h and phase in slot order)."""
    hg, gph, cs = ghost_props(x, h, phase, gsrc, skin)
    lo, inv_w, ncell = cell_grid(x, xg, cs)
    cell_of, cell_start, qs = cell_sort(x, xg, lo, inv_w, ncell)
    xs, hs, ts = slot_arrays(x, h, phase, xg, hg, gph, qs)
    return gph, ncell, cell_of, cell_start, qs, xs, hs, ts


@njit(cache=True)
def slot_arrays(x, h, phase, xg, hg, gph, qs):
    """Coordinates, h and tag (phase) of the points in slot (cell) order,
    contiguous: the cells of one row along axis 0 are one slot range."""
    d = x.shape[0]
    n = x.shape[1]
    nt = qs.shape[0]
    xs = np.empty((d, nt))
    hs = np.empty(nt)
    ts = np.empty(nt, np.int64)
    for slot in range(nt):
        q = qs[slot]
        if q < n:
            for a in range(d):
                xs[a, slot] = x[a, q]
            hs[slot] = h[q]
            ts[slot] = phase[q]
        else:
            for a in range(d):
                xs[a, slot] = xg[a, q - n]
            hs[slot] = hg[q - n]
            ts[slot] = gph[q - n]
    return xs, hs, ts


@njit(cache=True, inline="always")
def scan_work(d):
    """The work arrays of one scanning thread: (cell index per axis, stencil
    range starts, ends, the point's coordinates)."""
    nrow = 3 ** (d - 1)
    return (np.empty(d, np.int64), np.empty(nrow, np.int64), np.empty(nrow, np.int64),
            np.empty(d))


@njit(cache=True, inline="always")
def row_index(s, cc, ncell):
    """Index of the axis-0-first cell of stencil row s (of 3^(d-1)) around the
    cell cc: the row's offsets -1, 0, +1 along axes 1.. from s in base 3;
    -1 when the row lies outside the grid."""
    d = ncell.shape[0]
    t = s
    idx = 0
    stride = ncell[0]
    for a in range(1, d):
        ca = cc[a] + (t % 3) - 1
        t //= 3
        if ca < 0 or ca >= ncell[a]:
            return -1
        idx += ca * stride
        stride *= ncell[a]
    return idx


@njit(cache=True, inline="always")
def stencil_rows(sp, qs, cell_of, cell_start, ncell, cc, rlo, rhi):
    """The slot ranges [rlo[r], rhi[r]) point sp tests (half stencil: the later
    points of its own row of 3 cells along axis 0, the whole rows with a larger
    row index); returns (number of ranges, points in them)."""
    d = ncell.shape[0]
    nrow = 3 ** (d - 1)
    qp = qs[sp]
    rem = cell_of[qp]
    for a in range(d):
        cc[a] = rem % ncell[a]
        rem //= ncell[a]
    own = cell_of[qp] - cc[0]          # index of the row's first cell
    c0hi = cc[0] + 1 if cc[0] + 1 < ncell[0] else ncell[0] - 1
    c0lo = cc[0] - 1 if cc[0] > 0 else 0
    nr = 0
    need = 0
    for s in range(nrow):
        idx = row_index(s, cc, ncell)
        ok = idx >= 0
        if not ok or idx < own:
            continue
        rlo[nr] = sp + 1 if idx == own else cell_start[idx + c0lo]
        rhi[nr] = cell_start[idx + c0hi + 1]
        need += rhi[nr] - rlo[nr]
        nr += 1
    return nr, need


@njit(cache=True, inline="always")
def scan_point(sp, nr, rlo, rhi, qs, xs, hs, ts, skin, n, xp, bi, bj, bc, nc):
    """Test point sp against the points of its stencil ranges and append the
    candidates to (bi, bj, bc) from nc (room for every tested point is the
    caller's); returns the new count. A pair is stored (min, max) of the point
    indices, i.e. i < j for fluid pairs and (fluid, ghost) for wall pairs, with
    its class code 0 SAME, 1 WALL same phase, 2 WALL other phase, 3 MIXED;
    ghost-ghost pairs are dropped. No branches: every point of the ranges is
    tested and written, the count advances for a candidate."""
    d = xs.shape[0]
    for a in range(d):
        xp[a] = xs[a, sp]
    return scan_slots(qs[sp], xp, hs[sp] + skin, ts[sp], nr, rlo, rhi, qs, xs, hs, ts, n,
                      bi, bj, bc, nc)


@njit(cache=True, inline="always")
def scan_slots(qp, xp, hp, tp, nr, rlo, rhi, qs, xs, hs, ts, n, bi, bj, bc, nc):
    """Point qp (coordinates xp, h + skin hp, tag tp) against every slot of the
    ranges [rlo[r], rhi[r]): append the candidates (r < hp + h_q) to (bi, bj, bc)
    from nc as scan_point stores them; returns the new count."""
    d = xs.shape[0]
    gp = np.int64(qp >= n)
    for r in range(nr):
        for sq in range(rlo[r], rhi[r]):
            qq = qs[sq]
            r2 = 0.0
            for a in range(d):
                dxa = xs[a, sq] - xp[a]
                r2 += dxa * dxa
            rc = hp + hs[sq]
            gq = np.int64(qq >= n)
            lo_q = min(qp, qq)
            hi_q = max(qp, qq)
            wall = gp | gq
            other = np.int64(ts[sq] != tp)
            bi[nc] = lo_q
            bj[nc] = hi_q - n * wall
            bc[nc] = wall * (1 + other) + (1 - wall) * 3 * other
            nc += np.int64(r2 < rc * rc) & (1 - (gp & gq))
    return nc


@njit(cache=True)
def finish_list(x, h, gsrc, gwall, gph, skin, nbuild, bi, bj, bc, nc):
    """The NeighbourList of nc scanned candidates: stable-partitioned
    SAME | WALL same phase | WALL other phase | MIXED, and the stage work arrays."""
    d = x.shape[0]
    ng = gsrc.shape[0]
    cb = np.zeros(5, np.int64)
    counts = np.zeros(4, np.int64)
    for k in range(nc):
        counts[bc[k]] += 1
    for c in range(4):
        cb[c + 1] = cb[c] + counts[c]
    cij = np.empty((2, nc), np.int64)
    pos = cb[:4].copy()
    for k in range(nc):
        c = bc[k]
        cij[0, pos[c]] = bi[k]
        cij[1, pos[c]] = bj[k]
        pos[c] += 1
    vf = np.empty(1)
    vf[0] = skin
    nb = np.empty(1, np.int64)
    nb[0] = nbuild
    return NeighbourList(x.copy(), h.copy(), vf, cij, cb, nb, gsrc, gwall, gph,
                         np.empty(nc, np.int64), np.empty(nc, np.int64), np.empty(nc),
                         np.empty(nc), np.empty((d, nc)), np.empty((d, nc)),
                         np.empty(ng), np.empty(ng), np.empty(ng), np.empty(ng), np.empty(ng),
                         np.empty((d, ng)), np.empty((d, ng)), np.empty((d, ng)),
                         np.zeros(ng, np.int8))


@njit(cache=True)
def build_neighbour_list(x, h, phase, gsrc, gwall, xg, skin, cap, nbuild):
    """New neighbour list (build number nbuild) at positions x (fluid) and xg
    (the ghosts listed in gsrc/gwall, see walls.ghost_list): the candidate
    pairs within h_i + h_j + skin (cell grid of cell size 2 h_max + skin),
    stable-partitioned by class, and the stage work arrays. cap: expected
    number of candidates (0: unknown). One scan over the points in slot order
    into a growable buffer (threads.build_neighbour_list_threaded: the same
    scan on chunks of slots, the same list); on a graded lattice (h_max >=
    CLASS_RATIO h_min) the search by h class, build_by_class."""
    if graded(h):
        return build_by_class(x, h, phase, gsrc, gwall, xg, skin, cap, nbuild)
    d = x.shape[0]
    n = x.shape[1]
    ng = gsrc.shape[0]
    nt = n + ng
    gph, ncell, cell_of, cell_start, qs, xs, hs, ts = sorted_points(x, h, phase, gsrc, xg, skin)
    if cap <= 0:
        cap = 8 * nt
    if cap < 16:
        cap = 16
    bi = np.empty(cap, np.int64)
    bj = np.empty(cap, np.int64)
    bc = np.empty(cap, np.int64)
    nc = 0
    cc, rlo, rhi, xp = scan_work(d)
    for sp in range(nt):
        nr, need = stencil_rows(sp, qs, cell_of, cell_start, ncell, cc, rlo, rhi)
        bi, bj, bc = grow_buffers(bi, bj, bc, nc, need)
        nc = scan_point(sp, nr, rlo, rhi, qs, xs, hs, ts, skin, n, xp, bi, bj, bc, nc)
    return finish_list(x, h, gsrc, gwall, gph, skin, nbuild, bi, bj, bc, nc)


# ---------------------------------------------------------------------------
# Graded lattices: the search by smoothing-length class
# ---------------------------------------------------------------------------

#: h_max / h_min from which the search runs by h class (build_by_class): on a
#: uniform lattice (h within a factor 2) the one-grid search, bit for bit.
CLASS_RATIO = 2.0
#: at most this many h classes (a factor 2^(CLASSES - 1) of h between the
#: first and the last; any h beyond goes to the last)
CLASSES = 8


@njit(cache=True)
def graded(h):
    """Whether a build searches by h class (build_by_class): h_max >=
    CLASS_RATIO h_min over the particles (a ghost has its source's h)."""
    hmin = np.inf
    hmax = 0.0
    for i in range(h.shape[0]):
        if h[i] < hmin:
            hmin = h[i]
        if h[i] > hmax:
            hmax = h[i]
    return hmax >= CLASS_RATIO * hmin


@njit(cache=True)
def class_grid(pts, hp, tp, ids, w, nt):
    """The class's points ``ids`` sorted on cells of width >= w: (lo, 1/width,
    cells per axis, cell of each point indexed by global point, cell start
    slots, global point per slot, and coordinates, h and tag per slot)."""
    d = pts.shape[0]
    m = ids.shape[0]
    sub = np.empty((d, m))
    for k in range(m):
        for a in range(d):
            sub[a, k] = pts[a, ids[k]]
    empty = np.empty((d, 0))
    lo, inv_w, ncell = cell_grid(sub, empty, w)
    cell_loc, cell_start, qs_loc = cell_sort(sub, empty, lo, inv_w, ncell)
    cell_of = np.zeros(nt, np.int64)
    qs = np.empty(m, np.int64)
    xs = np.empty((d, m))
    hs = np.empty(m)
    ts = np.empty(m, np.int64)
    for k in range(m):
        cell_of[ids[k]] = cell_loc[k]
    for slot in range(m):
        q = ids[qs_loc[slot]]
        qs[slot] = q
        for a in range(d):
            xs[a, slot] = pts[a, q]
        hs[slot] = hp[q]
        ts[slot] = tp[q]
    return lo, inv_w, ncell, cell_of, cell_start, qs, xs, hs, ts


@njit(cache=True)
def grow_buffers(bi, bj, bc, nc, need):
    """The candidate buffers with room for ``need`` more after nc."""
    if nc + need <= bi.shape[0]:
        return bi, bj, bc
    m = max(2 * bi.shape[0], nc + need)
    nbi = np.empty(m, np.int64)
    nbj = np.empty(m, np.int64)
    nbc = np.empty(m, np.int64)
    nbi[:nc] = bi[:nc]
    nbj[:nc] = bj[:nc]
    nbc[:nc] = bc[:nc]
    return nbi, nbj, nbc


@njit(cache=True)
def h_classes(x, h, phase, gsrc, xg, skin):
    """The points of a build (fluid x, then the ghosts xg) by h class k =
    round(log2(h / h_min)) (at most CLASSES): (phase of each ghost, point
    coordinates, h and tag, the points of each class in index order, the
    count and the largest h of each class)."""
    d = x.shape[0]
    n = x.shape[1]
    ng = gsrc.shape[0]
    nt = n + ng
    hg, gph, _ = ghost_props(x, h, phase, gsrc, skin)
    pts = np.empty((d, nt))
    hp = np.empty(nt)
    tp = np.empty(nt, np.int64)
    for q in range(nt):
        for a in range(d):
            pts[a, q] = x[a, q] if q < n else xg[a, q - n]
        hp[q] = h[q] if q < n else hg[q - n]
        tp[q] = phase[q] if q < n else gph[q - n]
    hmin = np.inf
    for q in range(nt):
        if hp[q] < hmin:
            hmin = hp[q]
    cls = np.empty(nt, np.int64)
    count = np.zeros(CLASSES, np.int64)
    hcls = np.zeros(CLASSES)
    for q in range(nt):
        k = int(np.floor(np.log2(hp[q] / hmin) + 0.5))
        k = min(max(k, 0), CLASSES - 1)
        cls[q] = k
        count[k] += 1
        if hp[q] > hcls[k]:
            hcls[k] = hp[q]
    ids = []
    for k in range(CLASSES):
        ids.append(np.empty(count[k], np.int64))
    fill = np.zeros(CLASSES, np.int64)
    for q in range(nt):
        k = cls[q]
        ids[k][fill[k]] = q
        fill[k] += 1
    return gph, pts, hp, tp, ids, count, hcls


@njit(cache=True, inline="always")
def other_rows(qp, pts, lo, inv_w, ncell, cell_start, cc, rlo, rhi):
    """The slot ranges [rlo[r], rhi[r]) of the 3^d cells around point qp on
    another class's grid (lo, inv_w, ncell, cell_start), as rows along axis 0
    (a point beyond the grid: its nearest cells); returns (number of ranges,
    points in them)."""
    d = pts.shape[0]
    nrow = 3 ** (d - 1)
    for a in range(d):
        t = (pts[a, qp] - lo[a]) * inv_w[a]
        ca = int(t) if t >= 0.0 else -1
        if t >= ncell[a]:
            ca = ncell[a]
        cc[a] = ca
    c0lo = max(cc[0] - 1, 0)
    c0hi = min(cc[0] + 1, ncell[0] - 1)
    need = 0
    nr = 0
    for s in range(nrow):
        idx = row_index(s, cc, ncell)
        ok = idx >= 0
        if not ok or c0lo > c0hi:
            continue
        rlo[nr] = cell_start[idx + c0lo]
        rhi[nr] = cell_start[idx + c0hi + 1]
        need += rhi[nr] - rlo[nr]
        nr += 1
    return nr, need


@njit(cache=True)
def build_by_class(x, h, phase, gsrc, gwall, xg, skin, cap, nbuild):
    """build_neighbour_list for a graded lattice (h_max >= CLASS_RATIO h_min):
    the points (fluid and ghosts) go into classes of h, k = round(log2(h /
    h_min)), and each pair of classes is searched on a grid of its own: a
    class with itself by the one-grid half-stencil scan (stencil_rows,
    scan_point) on cells of 2 h_max(k) + skin; class k with a coarser class l
    by scanning the 3^d cells around each point of k on the grid of l's
    points, cells of h_max(k) + h_max(l) + skin. The same candidate
    criterion and storage as the one-grid scan (|x_i - x_j| < h_i + h_j +
    skin, (min, max) for fluid pairs, (fluid, ghost) for wall pairs, no
    ghost-ghost pair), each pair once; their order is by class pair, then by
    slot. On one grid of cells 2 h_max + skin a fine particle tests the
    (2 h_max / spacing)^d points of each of its cells, (0.3/0.0125)^2 = 576
    on R1's 0.0125 m box in a 0.1 m lattice: that build took 13 RHS."""
    d = x.shape[0]
    n = x.shape[1]
    nt = n + gsrc.shape[0]
    gph, pts, hp, tp, ids, count, hcls = h_classes(x, h, phase, gsrc, xg, skin)
    if cap <= 0:
        cap = 8 * nt
    if cap < 16:
        cap = 16
    bi = np.empty(cap, np.int64)
    bj = np.empty(cap, np.int64)
    bc = np.empty(cap, np.int64)
    nc = 0
    cc, rlo, rhi, xp = scan_work(d)
    for l in range(CLASSES):
        if count[l] == 0:
            continue
        # class l with itself: the one-grid scan on l's points
        lo, inv_w, ncell, cell_of, cell_start, qs, xs, hs, ts = class_grid(
            pts, hp, tp, ids[l], 2.0 * hcls[l] + skin, nt)
        for sp in range(count[l]):
            nr, need = stencil_rows(sp, qs, cell_of, cell_start, ncell, cc, rlo, rhi)
            bi, bj, bc = grow_buffers(bi, bj, bc, nc, need)
            nc = scan_point(sp, nr, rlo, rhi, qs, xs, hs, ts, skin, n, xp, bi, bj, bc, nc)
        # every finer class k < l against l's points
        for k in range(l):
            if count[k] == 0:
                continue
            lo, inv_w, ncell, cell_of, cell_start, qs, xs, hs, ts = class_grid(
                pts, hp, tp, ids[l], hcls[k] + hcls[l] + skin, nt)
            for kk in range(count[k]):
                qp = ids[k][kk]
                nr, need = other_rows(qp, pts, lo, inv_w, ncell, cell_start, cc, rlo, rhi)
                bi, bj, bc = grow_buffers(bi, bj, bc, nc, need)
                nc = scan_other(qp, pts, hp, tp, nr, rlo, rhi, qs, xs, hs, ts, skin, n, xp,
                                bi, bj, bc, nc)
    return finish_list(x, h, gsrc, gwall, gph, skin, nbuild, bi, bj, bc, nc)


@njit(cache=True, inline="always")
def scan_other(qp, pts, hp, tp, nr, rlo, rhi, qs, xs, hs, ts, skin, n, xp, bi, bj, bc, nc):
    """scan_point for a point qp of another (finer) class than the slots it
    tests (every slot of the ranges: the full stencil), stored alike."""
    for a in range(pts.shape[0]):
        xp[a] = pts[a, qp]
    return scan_slots(qp, xp, hp[qp] + skin, tp[qp], nr, rlo, rhi, qs, xs, hs, ts, n, bi, bj,
                      bc, nc)


# ---------------------------------------------------------------------------
# Cell order of the particles (memory locality)
# ---------------------------------------------------------------------------

@njit(cache=True)
def cell_order(x, width):
    """The permutation that stores particles in cell order: perm[k] is the
    particle to put at row k, the stable counting sort of the candidate
    search (cell_grid, cell_sort) on cells of the given width. Neighbours
    then sit in nearby rows, so a pair loop reads particle data from a few
    cache-resident stretches instead of all over the arrays."""
    if not (width > 0.0 and width < np.inf):
        width = 1.0                        # (a failing state: any order will do)
    xg = np.empty((x.shape[0], 0))
    lo, inv_w, ncell = cell_grid(x, xg, width)
    return cell_sort(x, xg, lo, inv_w, ncell)[2]


@njit(cache=True)
def reorder_particles(perm, y, phase, order, scratch):
    """Apply perm to the particle columns of y, phase and order, in place
    (scratch: a work array of y's shape)."""
    n = y.shape[1]
    for r in range(y.shape[0]):
        for k in range(n):
            scratch[r, k] = y[r, perm[k]]
    y[:, :] = scratch
    tmp = phase.copy()
    for k in range(n):
        phase[k] = tmp[perm[k]]
    tmp = order.copy()
    for k in range(n):
        order[k] = tmp[perm[k]]


# ---------------------------------------------------------------------------
# One-shot search and pair classes (flat pair lists; tests, analysis)
# ---------------------------------------------------------------------------

def find_pairs(x, h, n_real):
    """All interacting pairs of the particle set (x: (d, n), h: (n,)); points
    n_real.. are ghosts (never paired with each other). The same search and
    geometry as the stage (a Verlet list with zero skin).

    Returns (pi, pj, r, e, F) with e of shape (d, n_pairs), i < j."""
    x = np.ascontiguousarray(x, dtype=float)
    h = np.ascontiguousarray(h, dtype=float)
    d = x.shape[0]
    n = x.shape[1]
    nf = n_real if n_real < n else n
    dtag = dim_tag(d)
    xf = np.ascontiguousarray(x[:, :nf])
    hf = np.ascontiguousarray(h[:nf])
    xg = np.ascontiguousarray(x[:, nf:])
    hg = np.ascontiguousarray(h[nf:])
    # ghosts as their own sources' stand-ins: build with h of the ghost points
    ph = np.zeros(n, np.int64)
    gsrc = np.arange(nf, n, dtype=np.int64)
    st = build_neighbour_list(xf, h, ph, gsrc, np.empty((n - nf, 3), np.int64), xg, 0.0,
                              0, 1)
    cij = st.cand
    cb = st.bounds
    nc = cij.shape[1]
    pi = np.empty(nc, np.int64)
    pj = np.empty(nc, np.int64)
    rr = np.empty(nc)
    ee = np.empty((d, nc))
    ff = np.empty(nc)
    act = np.ones(n - nf, np.int8)
    k = fluid_pair_geometry(cij, cb[0], cb[1], xf, hf, pi, pj, rr, ee, ff, 0, dtag)
    k0 = k
    k = wall_pair_geometry(cij, cb[1], cb[3], xf, hf, xg, hg, act, pi, pj, rr, ee, ff, k, dtag)
    pj[k0:k] += nf
    k = fluid_pair_geometry(cij, cb[3], cb[4], xf, hf, pi, pj, rr, ee, ff, k, dtag)
    return pi[:k].copy(), pj[:k].copy(), rr[:k].copy(), np.ascontiguousarray(ee[:, :k]), ff[:k].copy()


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
