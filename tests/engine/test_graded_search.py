"""The Verlet-list build on a graded lattice (engine/neighbours.py
build_by_class): the points searched by smoothing-length class, each pair of
classes on a grid of its own cell size, must list exactly the candidates of
the one-grid search (cells of 2 h_max + skin), class by class — every fluid
pair within h_i + h_j + skin, every fluid particle with every wall ghost
within it, no ghost-ghost pair — and a uniform lattice must keep the one-grid
search, bit for bit."""
import numpy as np

from sphimpact.cases.setup import graded_lattice
from sphimpact.engine import neighbours as N
from sphimpact.engine.threads import build_neighbour_list_threaded


def _one_grid(x, h, phase, gsrc, gwall, xg, skin):
    """The one-grid search of build_neighbour_list (whatever the h range)."""
    n = x.shape[1]
    nt = n + gsrc.shape[0]
    gph, ncell, cell_of, cell_start, qs, xs, hs, ts = N.sorted_points(x, h, phase, gsrc, xg, skin)
    cc, rlo, rhi, xp = N.scan_work(x.shape[0])
    need_all = 0
    for sp in range(nt):
        need_all += N.stencil_rows(sp, qs, cell_of, cell_start, ncell, cc, rlo, rhi)[1]
    bi = np.empty(need_all, np.int64)
    bj = np.empty_like(bi)
    bc = np.empty_like(bi)
    nc = 0
    for sp in range(nt):
        nr, _ = N.stencil_rows(sp, qs, cell_of, cell_start, ncell, cc, rlo, rhi)
        nc = N.scan_point(sp, nr, rlo, rhi, qs, xs, hs, ts, skin, n, xp, bi, bj, bc, nc)
    return N.finish_list(x, h, gsrc, gwall, gph, skin, 1, bi, bj, bc, nc)


def _graded_set(d=2):
    """Three nested 2:1 boxes (8:1 overall), jittered, two phases, a symmetry
    plane's ghosts (the mirror images of the particles near x = 0)."""
    rng = np.random.default_rng(1)
    if d == 2:
        x, om = graded_lattice([0.0, 0.0], [4.0, 3.0], 0.1,
                               [([0.0, 0.0], [1.5, 0.8], 8), ([0.0, 0.0], [2.0, 1.2], 4),
                                ([0.0, 0.0], [2.5, 1.5], 2)])
    else:
        x, om = graded_lattice([0.0], [6.0], 0.05, [([0.0], [1.0], 8), ([0.0], [1.5], 4),
                                                   ([0.0], [2.0], 2)])
    x = x + 0.1 * om ** (1.0 / d) * rng.standard_normal(x.shape)
    h = 1.5 * om ** (1.0 / d)
    phase = (x[-1] > 0.6 * x[-1].max()).astype(np.int64)
    sel = np.flatnonzero(x[0] < 0.35)
    gsrc = sel.astype(np.int64)
    gwall = np.zeros((len(sel), 3), np.int64)
    xg = x[:, sel].copy()
    xg[0] = -xg[0]
    return x, h, phase, gsrc, gwall, xg, 0.4 * h.min()


def _pairs(nl, c):
    return set(map(tuple, nl.cand[:, nl.bounds[c]:nl.bounds[c + 1]].T))


def test_class_search_lists_the_one_grid_candidates():
    for d in (1, 2):
        x, h, phase, gsrc, gwall, xg, skin = _graded_set(d)
        assert N.graded(h)
        ref = _one_grid(x, h, phase, gsrc, gwall, xg, skin)
        # every class in 2D (in 1D no ghost of the other phase)
        assert all(ref.bounds[c + 1] > ref.bounds[c] for c in range(4) if d == 2 or c != 2)
        for nl in (N.build_neighbour_list(x, h, phase, gsrc, gwall, xg, skin, 0, 1),
                   N.build_by_class(x, h, phase, gsrc, gwall, xg, skin, 100, 1),
                   build_neighbour_list_threaded(2, x, h, phase, gsrc, gwall, xg, skin, 0, 1)):
            assert np.array_equal(nl.bounds, ref.bounds)
            for c in range(4):
                assert _pairs(nl, c) == _pairs(ref, c)
            # fluid pairs stored (min, max), each once
            same = nl.cand[:, :nl.bounds[1]]
            assert np.all(same[0] < same[1])
            assert len(_pairs(nl, 0)) == nl.bounds[1]
        # the threaded class search: the serial list bit for bit (each scan's
        # chunks joined in chunk order), also with a capacity hint far too small
        ser = N.build_by_class(x, h, phase, gsrc, gwall, xg, skin, 0, 1)
        for nt in (2, 3):
            for cap in (0, 100):
                thr = build_neighbour_list_threaded(nt, x, h, phase, gsrc, gwall, xg, skin, cap, 1)
                assert np.array_equal(thr.cand, ser.cand) and np.array_equal(thr.bounds, ser.bounds)


def test_uniform_lattice_keeps_the_one_grid_search():
    rng = np.random.default_rng(5)
    n = 3000
    x = rng.uniform(0.0, 5.0, (2, n))
    h = 0.12 * rng.uniform(0.75, 1.45, n)           # h_max < 2 h_min
    phase = rng.integers(0, 2, n).astype(np.int64)
    e = np.zeros(0, np.int64)
    assert not N.graded(h)
    nl = N.build_neighbour_list(x, h, phase, e, np.zeros((0, 3), np.int64), np.zeros((2, 0)),
                                0.05, 0, 1)
    ref = _one_grid(x, h, phase, e, np.zeros((0, 3), np.int64), np.zeros((2, 0)), 0.05)
    assert np.array_equal(nl.cand, ref.cand) and np.array_equal(nl.bounds, ref.bounds)
