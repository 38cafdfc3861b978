"""Tests of sphimpact.renormalisation (and the renormalised MUSCL gradients
and limiters of sphimpact.muscl), docs/METHOD.md §2.4-2.5:

    M_i = sum_j omega_j grad_i W_ij (x) (x_j - x_i),   B_i = M_i^-1
    grad f_i = B_i sum_j omega_j (f_j - f_i) grad_i W_ij
    A_ij = 1/2 (B_i + B_j) grad_i W_ij,   A_ji = -A_ij

Independent references: M_i assembled here by numpy from the pair geometry
(and from an O(n^2) brute force for the wall-ghost case), numpy.linalg.inv,
the exact gradient of a linear field, and the limiter definitions.

Tolerances:
* Linear fields: on the perturbed lattices M ~ I (condition number < 10),
  f_j - f_i loses ~ eps |f| / |grad f . dx| ~ 1e-15 relative, summed over
  ~ 10-30 neighbours: the gradients are exact to ~1e-14; 1e-12 relative to
  |grad f| is asserted (observed <= 6e-15). Without B the error is O(jitter),
  asserted > 1e-3 (observed 0.13-0.20).
* B against numpy.linalg.inv of the reference M: 1e-12 relative (cond < 10).
* Antisymmetry A_ji = -A_ij: bitwise (B_i + B_j = B_j + B_i in floating point).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from sphimpact.engine.flat_pairs import (correction_matrices, pair_vectors_plain,
                                         pair_vectors_renormalised, primitive_gradients)
from sphimpact.engine.neighbours import WALL, classify_pairs, find_pairs
from sphimpact.physics.muscl import MINMOD, VANLEER, minmod, van_leer, van_leer_pair
from sphimpact.physics.renormalisation import DET_MIN

JITTER = 0.2
ETA = 1.5


def lattice(d, nside, dx, rng, jitter=JITTER):
    """Perturbed lattice: nside^d points at (k + 1/2) dx plus uniform jitter
    of +-jitter dx per coordinate."""
    g = (np.arange(nside) + 0.5) * dx
    grids = np.meshgrid(*([g] * d), indexing="ij")
    x = np.array([gg.ravel() for gg in grids], dtype=float)
    x += jitter * dx * rng.uniform(-1.0, 1.0, x.shape)
    return np.ascontiguousarray(x)


def _setup(d, nside, dx, seed, jitter=JITTER, phase=None):
    rng = np.random.default_rng(seed)
    x = lattice(d, nside, dx, rng, jitter)
    n = x.shape[1]
    omega = dx ** d * rng.uniform(0.9, 1.1, n)
    h = np.full(n, ETA * dx)
    if phase is None:
        phase = np.zeros(n, np.int64)
    pi, pj, rr, ee, ff = find_pairs(x, h, n)
    cls = classify_pairs(pi, pj, phase, n)
    return x, omega, h, phase, (pi, pj, rr, ee, ff, cls)


def _interior(x, dx, nside, margin):
    lo, hi = margin * dx, (nside - margin) * dx
    return np.all((x > lo) & (x < hi), axis=0)


def _ref_m(x, omega, pairs, n):
    pi, pj, rr, ee, ff, cls = pairs
    d = x.shape[0]
    m = np.zeros((n, d, d))
    gradw = ff * ee                                     # grad_i W_ij, (d, npairs)
    xij = x[:, pj] - x[:, pi]
    t = np.einsum("ak,bk->kab", gradw, xij)             # grad_i W_ij (x) (x_j - x_i)
    np.add.at(m, pi, omega[pj][:, None, None] * t)
    # from j: grad_j W_ji (x) (x_i - x_j) = (-gradw) (x) (-xij), the same tensor
    np.add.at(m, pj, omega[pi][:, None, None] * t)
    return m


def _sph_gradient(f, omega, pairs, n, bmat=None):
    """grad f_i = B_i sum_j omega_j (f_j - f_i) grad_i W_ij, written with numpy."""
    pi, pj, rr, ee, ff, cls = pairs
    d = ee.shape[0]
    df = f[pj] - f[pi]
    gradw = ff * ee
    g = np.zeros((n, d))
    np.add.at(g, pi, (omega[pj] * df * gradw).T)
    # j side: omega_i (f_i - f_j) grad_j W_ji = omega_i df gradw
    np.add.at(g, pj, (omega[pi] * df * gradw).T)
    if bmat is not None:
        g = np.einsum("iab,ib->ia", bmat, g)
    return g


@pytest.mark.parametrize("d,nside", [(1, 60), (2, 18)])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_linear_gradient_exact_with_renormalisation(d, nside, seed):
    dx = 0.1
    x, omega, h, phase, pairs = _setup(d, nside, dx, seed)
    n = x.shape[1]
    rng = np.random.default_rng(seed + 50)
    gvec = rng.uniform(-2.0, 2.0, d)
    f = 3.0 + gvec @ x
    bmat = correction_matrices(*pairs, phase, omega, n, False)
    # the matrices against numpy
    mref = _ref_m(x, omega, pairs, n)
    inner = _interior(x, dx, nside, 4.0)
    assert np.abs(np.linalg.det(mref[inner]) - 1).max() < 0.5   # full neighbourhoods ~ I
    assert inner.sum() >= (4 if d == 2 else 20)
    binv = np.linalg.inv(mref[inner])
    assert np.abs(bmat[inner] - binv).max() <= 1e-12 * np.abs(binv).max()
    # renormalised: exact (everywhere B is not the fallback, interior at least)
    g_ren = _sph_gradient(f, omega, pairs, n, bmat)
    err = np.abs(g_ren - gvec).max(axis=1) / np.abs(gvec).max()
    assert err[inner].max() < 1e-12, err[inner].max()
    full = np.linalg.det(mref) > DET_MIN
    assert err[full].max() < 1e-12
    # plain SPH gradient: not exact on the jittered lattice
    g_pl = _sph_gradient(f, omega, pairs, n, None)
    err_pl = np.abs(g_pl - gvec).max(axis=1) / np.abs(gvec).max()
    assert err_pl[inner].max() > 1e-3, err_pl[inner].max()


@pytest.mark.parametrize("d,nside", [(1, 60), (2, 18)])
def test_primitive_gradients_linear_fields(d, nside):
    """flat_pairs.primitive_gradients with the same-phase B: linear p and u exact."""
    dx = 0.05
    x, omega, h, phase, pairs = _setup(d, nside, dx, 11)
    n = x.shape[1]
    pi, pj, rr, ee, ff, cls = pairs
    rng = np.random.default_rng(3)
    gp = rng.uniform(-1e5, 1e5, d)
    gu = rng.uniform(-10.0, 10.0, (d, d))        # du_a/dx_b
    p = 1e5 + gp @ x
    u = np.ascontiguousarray(rng.uniform(-2, 2, d)[:, None] + gu @ x)
    bsame = correction_matrices(pi, pj, rr, ee, ff, cls, phase, omega, n, True)
    grad = primitive_gradients(pi, pj, rr, ee, ff, phase, omega, p, u, bsame, n)
    assert grad.shape == (n, 1 + d, d)
    inner = _interior(x, dx, nside, 4.0)
    assert np.abs(grad[inner, 0] - gp).max() < 1e-12 * np.abs(gp).max()
    for a in range(d):
        assert np.abs(grad[inner, 1 + a] - gu[a]).max() < 1e-12 * np.abs(gu).max()
    # and it agrees with the numpy gradient of this file everywhere
    gref = _sph_gradient(p, omega, pairs, n, bsame)
    assert np.abs(grad[:, 0] - gref).max() < 1e-12 * np.abs(gp).max()


def test_gradients_never_mix_phases():
    """Two phases: the MUSCL gradient of particle i only sees its own phase, and
    the same-phase M is normalised over same-phase neighbours only."""
    d, nside, dx = 2, 16, 0.1
    rng = np.random.default_rng(5)
    x = lattice(d, nside, dx, rng)
    n = x.shape[1]
    phase = (x[0] > 0.8).astype(np.int64)
    omega = np.full(n, dx * dx)
    h = np.full(n, ETA * dx)
    pi, pj, rr, ee, ff = find_pairs(x, h, n)
    cls = classify_pairs(pi, pj, phase, n)
    gp = np.array([3.0, -1.0])
    # a field linear in each phase, with a jump of 1e6 across the interface
    p = gp @ x + 1e6 * phase
    u = np.zeros((d, n))
    bsame = correction_matrices(pi, pj, rr, ee, ff, cls, phase, omega, n, True)
    grad = primitive_gradients(pi, pj, rr, ee, ff, phase, omega, p, u, bsame, n)
    ok = _interior(x, dx, nside, 4.0)   # interior of the box (interface included)
    # a single cross-phase term would add ~ 1e6/dx to the gradient; round-off of
    # p_j - p_i at |p| ~ 1e6 is ~ 1e-10, / dx and summed: ~ 1e-9 (observed 5e-10)
    assert np.abs(grad[ok, 0] - gp).max() < 1e-8


def test_guarded_inversion_falls_back_to_identity():
    # 2D: a particle far from all others (no neighbour: M = 0), and a particle
    # whose neighbours are all on one line (M of rank 1, det = 0)
    dx = 0.1
    xs = [[5.0, 5.0]] + [[k * dx, 0.0] for k in range(8)]
    x = np.ascontiguousarray(np.array(xs).T)
    n = x.shape[1]
    phase = np.zeros(n, np.int64)
    omega = np.full(n, dx * dx)
    h = np.full(n, ETA * dx)
    pairs = find_pairs(x, h, n)
    cls = classify_pairs(pairs[0], pairs[1], phase, n)
    b = correction_matrices(*pairs, cls, phase, omega, n, False)
    assert np.isfinite(b).all()
    assert np.array_equal(b, np.broadcast_to(np.eye(2), (n, 2, 2)))
    # 1D: isolated particle, and a particle alone in its phase (same_phase_only)
    x1 = np.array([[0.0, 10.0, 10.1, 10.2, 10.3, 10.4]])
    ph = np.array([0, 0, 0, 1, 0, 0], np.int64)
    om = np.full(6, 0.1)
    h1 = np.full(6, 0.15)
    pairs = find_pairs(x1, h1, 6)
    cls = classify_pairs(pairs[0], pairs[1], ph, 6)
    b_all = correction_matrices(*pairs, cls, ph, om, 6, False)
    b_same = correction_matrices(*pairs, cls, ph, om, 6, True)
    assert b_all[0, 0, 0] == 1.0 and b_same[0, 0, 0] == 1.0
    assert b_same[3, 0, 0] == 1.0                    # phase-1 particle: no partner
    assert b_all[3, 0, 0] != 1.0                     # but it has neighbours overall
    mref = _ref_m(x1, om, (*pairs, cls), 6)
    assert b_all[3, 0, 0] == pytest.approx(1.0 / mref[3, 0, 0], rel=1e-13)


@pytest.mark.parametrize("d", [1, 2])
def test_correction_is_scale_invariant(d):
    """M is dimensionless, so the guard (DET_MIN) and B do not depend on the
    length scale (model scale 1/40 must behave like full scale)."""
    base = _setup(d, 40 if d == 1 else 14, 1.0, 21)
    small = 1.0 / 40.0 * 1e-3
    x, omega, h, phase, pairs = base
    n = x.shape[1]
    b1 = correction_matrices(*pairs, phase, omega, n, False)
    xs = np.ascontiguousarray(x * small)
    p2 = find_pairs(xs, h * small, n)
    cls2 = classify_pairs(p2[0], p2[1], phase, n)
    b2 = correction_matrices(*p2, cls2, phase, omega * small ** d, n, False)
    assert np.abs(b1 - b2).max() < 1e-11


@pytest.mark.parametrize("d,nside", [(1, 40), (2, 14)])
def test_pair_vectors_antisymmetric_and_formula(d, nside):
    x, omega, h, phase, pairs = _setup(d, nside, 0.1, 4)
    n = x.shape[1]
    pi, pj, rr, ee, ff, cls = pairs
    b = correction_matrices(*pairs, phase, omega, n, False)
    src = np.zeros(0, np.int64)
    a = pair_vectors_renormalised(pi, pj, ee, ff, b, src, n)
    ref = 0.5 * np.einsum("kab,bk->ak", b[pi] + b[pj], ff * ee)
    assert np.abs(a - ref).max() <= 1e-13 * np.abs(ref).max()
    # the same pair seen from j: A_ji = 1/2 (B_j + B_i) grad_j W_ji = -A_ij
    a_swapped = pair_vectors_renormalised(pj, pi, np.ascontiguousarray(-ee), ff, b, src, n)
    assert np.array_equal(a_swapped, -a)
    # without renormalisation A = grad_i W_ij = F e
    plain = pair_vectors_plain(ee, ff)
    assert np.array_equal(plain, ff * ee)
    assert np.array_equal(pair_vectors_plain(np.ascontiguousarray(-ee), ff), -plain)
    # B symmetric (M is a sum of symmetric tensors e (x) e)
    assert np.abs(b - b.transpose(0, 2, 1)).max() <= 1e-14 * np.abs(b).max()


def test_wall_ghosts_in_correction_and_pair_vectors():
    """A 2D lattice with a mirror wall at x = 0 (ghosts made here): a ghost adds
    to the M of its fluid neighbour only, and A of a wall pair uses the B of the
    ghost's source. On an exact lattice the mirror completes the neighbourhood:
    the M of a particle next to the wall equals the interior M."""
    dx = 0.1
    nside = 14
    g = (np.arange(nside) + 0.5) * dx
    X, Y = np.meshgrid(g, g, indexing="ij")
    xf = np.array([X.ravel(), Y.ravel() + 10.0])     # far from y walls: only x = 0
    n = xf.shape[1]
    near = np.nonzero(xf[0] < 2 * ETA * dx * 2)[0]
    xg = xf[:, near].copy()
    xg[0] *= -1.0
    x = np.ascontiguousarray(np.concatenate([xf, xg], axis=1))
    src = near.astype(np.int64)
    ne = x.shape[1]
    omega = np.full(ne, dx * dx)
    h = np.full(ne, ETA * dx)
    phase = np.zeros(ne, np.int64)
    pi, pj, rr, ee, ff = find_pairs(x, h, n)
    cls = classify_pairs(pi, pj, phase, n)
    assert (cls == WALL).any()
    b = correction_matrices(pi, pj, rr, ee, ff, cls, phase, omega, n, False)
    # brute-force M over all neighbours (fluid and ghost) of each fluid particle
    m = np.zeros((n, 2, 2))
    for i in range(n):
        dxv = x - x[:, i:i + 1]
        r = np.sqrt((dxv ** 2).sum(axis=0))
        k = (r > 0) & (r < 2 * ETA * dx)
        q = r[k] / (ETA * dx)
        fk = 35.0 / (4.0 * math.pi * (ETA * dx) ** 3) * q * (1 - q / 2) ** 3
        e = dxv[:, k] / r[k]
        m[i] = np.einsum("k,ak,bk->ab", omega[k] * fk * r[k], e, e)
    assert np.abs(np.linalg.inv(m) - b).max() < 1e-12
    # wall row (x = dx/2) vs a row in the middle: same M (mirror completes the lattice)
    row0 = np.nonzero(np.isclose(xf[0], 0.5 * dx) & np.isclose(xf[1], 10.0 + 7.5 * dx))[0][0]
    mid = np.nonzero(np.isclose(xf[0], 6.5 * dx) & np.isclose(xf[1], 10.0 + 7.5 * dx))[0][0]
    assert np.abs(m[row0] - m[mid]).max() < 1e-13
    assert np.abs(b[row0] - b[mid]).max() < 1e-12
    # A of wall pairs: 1/2 (B_i + B_src(j)) F e
    a = pair_vectors_renormalised(pi, pj, ee, ff, b, src, n)
    w = np.nonzero(cls == WALL)[0]
    bj = b[src[pj[w] - n]]
    ref = 0.5 * np.einsum("kab,bk->ak", b[pi[w]] + bj, ff[w] * ee[:, w])
    assert np.abs(a[:, w] - ref).max() <= 1e-14 * np.abs(ref).max()


# ---------------------------------------------------------------------------
# limiters (muscl.py)
# ---------------------------------------------------------------------------

def _pairs_ab():
    rng = np.random.default_rng(0)
    vals = np.concatenate([rng.standard_normal(300) * 10.0 ** rng.integers(-6, 6, 300),
                           [0.0, 1.0, -1.0, 2.0, -2.0, 1e-30, -1e30]])
    a = rng.choice(vals, 2000)
    b = rng.choice(vals, 2000)
    return list(zip(a.tolist(), b.tolist())) + [(1.0, 1.0), (0.0, 0.0), (3.0, 0.0), (2.0, -2.0)]


@pytest.mark.parametrize("lim", [minmod, van_leer], ids=["minmod", "vanleer"])
def test_limiter_properties(lim):
    for a, b in _pairs_ab():
        v = lim(a, b)
        assert lim(b, a) == pytest.approx(v, rel=1e-15, abs=0.0)   # symmetric
        if a * b <= 0.0:
            assert v == 0.0                                    # opposite signs, or a zero
            continue
        assert math.copysign(1.0, v) == math.copysign(1.0, a)   # same sign as the slopes
        mn = min(abs(a), abs(b))
        if lim is minmod:
            assert abs(v) == mn                                # picks the smaller slope
        else:
            assert abs(v) <= 2.0 * mn * (1 + 1e-15)              # TVD bound
            assert abs(v) >= mn * (1 - 1e-15)                    # harmonic mean >= min
            assert abs(v) <= max(abs(a), abs(b)) * (1 + 1e-15)
        assert lim(a, a) == pytest.approx(a, rel=1e-15)         # consistent
        assert lim(-a, -b) == pytest.approx(-v, rel=1e-15)      # odd


def test_van_leer_pair_is_two_van_leers():
    """The shared-division pair (the MUSCL flux loop's) against two van_leer
    calls: every sign combination, zeros, and magnitudes from 1e-160 (where the
    product of the two denominators would underflow: the fallback divides twice)
    to 1e30. 4 ulps: the shared form rounds three multiplications and one
    division against one multiplication and one division per side."""
    rng = np.random.default_rng(1)
    vals = np.concatenate([rng.standard_normal(200) * 10.0 ** rng.integers(-6, 6, 200),
                           [0.0, 1.0, -1.0, 1e-160, -1e-160, 1e30]])
    n_fallback = 0
    triples = [tuple(rng.choice(vals, 3)) for _ in range(4000)]
    triples += [(1e-160, 3e-160, 2e-160), (-1e-160, -1e-160, -1e-160), (1e-160, -1.0, 1e-160)]
    for a, b, dphi in triples:
        li, lj = van_leer_pair(a, b, dphi)
        for got, want in ((li, van_leer(a, dphi)), (lj, van_leer(b, dphi))):
            assert got == pytest.approx(want, rel=4 * 2.2e-16, abs=0.0), (a, b, dphi)
        qa = a + dphi if a * dphi > 0 else 1.0
        qb = b + dphi if b * dphi > 0 else 1.0
        n_fallback += abs(qa * qb) <= 1e-290
    assert n_fallback > 0          # the fallback branch was exercised


def test_limiter_ids():
    assert (MINMOD, VANLEER) == (0, 1)
    assert van_leer(1.0, 3.0) == pytest.approx(1.5)
    assert minmod(1.0, 3.0) == 1.0 and minmod(-1.0, -3.0) == -1.0
