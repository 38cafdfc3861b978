"""MUSCL reconstruction (Van Leer 1979) on primitive variables, per pair,
within one phase (docs/METHOD.md §2.4).

    Delta = phi_j - phi_i,  s_i = grad phi_i . (x_j - x_i),  s_j = grad phi_j . (x_j - x_i)
    phi_L = phi_i + 1/2 lim(s_i, Delta),   phi_R = phi_j - 1/2 lim(s_j, Delta)

Variables: pressure and every velocity component. Gradients are
renormalised with the same-phase correction matrix (renormalisation.py) and
summed over same-phase neighbours and same-phase wall ghosts only:

    grad phi_i = B_i sum_j omega_j (phi_j - phi_i) grad_i W_ij   (same-phase j)

The stage sums M (same phase) and the gradient sums in one pass per pair
range (``same_phase_sums_fluid``, ``same_phase_sums_wall``), inverts M and
applies B in place (``apply_correction``); engine/flat_pairs.py
``primitive_gradients`` does the same on a flat pair list.
"""
import numpy as np
from numba import njit


MINMOD, VANLEER = 0, 1
LIMITERS = {"minmod": MINMOD, "vanleer": VANLEER}


@njit(cache=True)
def minmod(a, b):
    if a * b <= 0.0:
        return 0.0
    if abs(a) < abs(b):
        return a
    return b


@njit(cache=True)
def van_leer(a, b):
    """Harmonic-mean limiter 2ab/(a+b) for slopes of the same sign."""
    ab = a * b
    if ab <= 0.0:
        return 0.0
    return 2.0 * ab / (a + b)


@njit(cache=True)
def limited_states(phi_i, phi_j, s_i, s_j, r, limiter):
    """(phi_L, phi_R) of a pair at its midpoint: phi_L = phi_i + 1/2 lim(s_i r, Delta),
    phi_R = phi_j - 1/2 lim(s_j r, Delta), Delta = phi_j - phi_i, s the slopes
    grad phi . e of each side (MINMOD or VANLEER)."""
    dphi = phi_j - phi_i
    if limiter == MINMOD:
        return phi_i + 0.5 * minmod(s_i * r, dphi), phi_j - 0.5 * minmod(s_j * r, dphi)
    li, lj = van_leer_pair(s_i * r, s_j * r, dphi)
    return phi_i + 0.5 * li, phi_j - 0.5 * lj


#: Below this product of the two sides' denominators van_leer_pair divides
#: twice (the shared division's product would lose range: ~1e-154 per side).
_PAIR_TINY = 1e-290


@njit(cache=True, inline="always")
def van_leer_pair(a, b, dphi):
    """(van_leer(a, dphi), van_leer(b, dphi)) from one division: with
    q_a = a + dphi and q_b = b + dphi (1 where that side's limiter is 0),
    2 a dphi / q_a = 2 a dphi q_b / (q_a q_b); equal to the two divisions to
    round-off (a few ulps). Written with selects, no branch per side."""
    ad = a * dphi
    bd = b * dphi
    na = 2.0 * ad if ad > 0.0 else 0.0
    nb = 2.0 * bd if bd > 0.0 else 0.0
    qa = a + dphi if ad > 0.0 else 1.0
    qb = b + dphi if bd > 0.0 else 1.0
    qq = qa * qb
    if abs(qq) > _PAIR_TINY:
        x = 1.0 / qq
        return na * qb * x, nb * qa * x
    return na / qa, nb / qb


@njit(cache=True)
def same_phase_sums_fluid(k0, k1, pi, pj, rr, ee, ff, omega, p, u, m, g, dtag):
    """Over same-phase fluid pairs [k0, k1): the same-phase M (upper triangle)
    and the gradient sums g[i, v] += omega_j (phi_j - phi_i) F e of
    phi = (p, u_0, .., u_{d-1}), both particles
    (j: omega_i (phi_i - phi_j)(-F e) = omega_i (phi_j - phi_i) F e)."""
    d = dtag.ndim   # dtag: an array of ndim d, so that d is a compile-time constant
    for k in range(k0, k1):
        i = pi[k]
        j = pj[k]
        fk = ff[k]
        w = fk * rr[k]
        oi = omega[i]
        oj = omega[j]
        for a in range(d):
            wa = w * ee[a, k]
            for b in range(a, d):
                t = wa * ee[b, k]
                m[i, a, b] += oj * t
                m[j, a, b] += oi * t
        dphi = p[j] - p[i]
        for a in range(d):
            t = dphi * fk * ee[a, k]
            g[i, 0, a] += oj * t
            g[j, 0, a] += oi * t
        for v in range(d):
            dphi = u[v, j] - u[v, i]
            for a in range(d):
                t = dphi * fk * ee[a, k]
                g[i, 1 + v, a] += oj * t
                g[j, 1 + v, a] += oi * t


@njit(cache=True)
def same_phase_sums_wall(k0, k1, pi, pj, rr, ee, ff, p, u, omegag, pg, ug, m, g, dtag):
    """The same over same-phase wall pairs [k0, k1) (j = ghost): fluid side only."""
    d = dtag.ndim   # dtag: an array of ndim d, so that d is a compile-time constant
    for k in range(k0, k1):
        i = pi[k]
        q = pj[k]
        fk = ff[k]
        w = fk * rr[k]
        og = omegag[q]
        for a in range(d):
            wa = w * ee[a, k]
            for b in range(a, d):
                m[i, a, b] += og * (wa * ee[b, k])
        dphi = pg[q] - p[i]
        for a in range(d):
            g[i, 0, a] += og * (dphi * fk * ee[a, k])
        for v in range(d):
            dphi = ug[v, q] - u[v, i]
            for a in range(d):
                g[i, 1 + v, a] += og * (dphi * fk * ee[a, k])


@njit(cache=True)
def apply_correction(bmat, g, dtag):
    """g[i, v] <- B_i g[i, v] in place."""
    n = g.shape[0]
    d = dtag.ndim
    nv = 1 + d
    tmp = np.empty(d)
    for i in range(n):
        for v in range(nv):
            for b in range(d):
                tmp[b] = g[i, v, b]
            for a in range(d):
                s = 0.0
                for b in range(d):
                    s += bmat[i, a, b] * tmp[b]
                g[i, v, a] = s
