"""Renormalisation: first-order consistent kernel gradients (PHYSICS.md §2;
Vila 1999, Oger et al. 2007).

    M_i = sum_j omega_j grad_i W_ij (x) (x_j - x_i),   B_i = M_i^-1
    A_ij = 1/2 (B_i + B_j) grad_i W_ij                 (A_ji = -A_ij)

The inversion is guarded: an ill-conditioned M (sparse neighbourhoods, a
particle alone in its phase) falls back to B = I. Without renormalisation
A_ij = grad_i W_ij.
"""
import numpy as np
from numba import njit

from .neighbours import WALL

DET_MIN = 1.0e-3  # M is ~I in a full neighbourhood; below this, B = I


@njit(cache=True)
def _invert_guarded(m, d, out):
    if d == 1:
        det = m[0, 0]
        if det > DET_MIN:
            out[0, 0] = 1.0 / det
            return
    elif d == 2:
        det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
        if det > DET_MIN:
            out[0, 0] = m[1, 1] / det
            out[1, 1] = m[0, 0] / det
            out[0, 1] = -m[0, 1] / det
            out[1, 0] = -m[1, 0] / det
            return
    else:
        det = (m[0, 0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1])
               - m[0, 1] * (m[1, 0] * m[2, 2] - m[1, 2] * m[2, 0])
               + m[0, 2] * (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]))
        if det > DET_MIN:
            out[0, 0] = (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1]) / det
            out[0, 1] = (m[0, 2] * m[2, 1] - m[0, 1] * m[2, 2]) / det
            out[0, 2] = (m[0, 1] * m[1, 2] - m[0, 2] * m[1, 1]) / det
            out[1, 0] = (m[1, 2] * m[2, 0] - m[1, 0] * m[2, 2]) / det
            out[1, 1] = (m[0, 0] * m[2, 2] - m[0, 2] * m[2, 0]) / det
            out[1, 2] = (m[0, 2] * m[1, 0] - m[0, 0] * m[1, 2]) / det
            out[2, 0] = (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]) / det
            out[2, 1] = (m[0, 1] * m[2, 0] - m[0, 0] * m[2, 1]) / det
            out[2, 2] = (m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]) / det
            return
    for a in range(d):
        for b in range(d):
            out[a, b] = 1.0 if a == b else 0.0


@njit(cache=True)
def correction_matrices(pi, pj, rr, ee, ff, cls, phasee, omegae, n_real, same_phase_only):
    """B_i for the fluid particles, (n_real, d, d). With same_phase_only, M is
    summed over same-phase neighbours (and same-phase wall ghosts) only: the
    normalisation of MUSCL gradients, which never mix phases."""
    d = ee.shape[0]
    m = np.zeros((n_real, d, d))
    for k in range(pi.shape[0]):
        i = pi[k]
        j = pj[k]
        if same_phase_only and phasee[i] != phasee[j]:
            continue
        # grad_i W_ij (x) (x_j - x_i) = F r e(x)e, the same for j
        w = ff[k] * rr[k]
        for a in range(d):
            for b in range(d):
                t = w * ee[a, k] * ee[b, k]
                m[i, a, b] += omegae[j] * t
                if cls[k] != WALL:
                    m[j, a, b] += omegae[i] * t
    out = np.empty((n_real, d, d))
    for i in range(n_real):
        _invert_guarded(m[i], d, out[i])
    return out


@njit(cache=True)
def pair_vectors_renormalised(pi, pj, ee, ff, bmat, src, n_real):
    """A_ij = 1/2 (B_i + B_j) F_ij e_ij; a ghost uses the B of its source."""
    d = ee.shape[0]
    npairs = pi.shape[0]
    a_vec = np.empty((d, npairs))
    for k in range(npairs):
        i = pi[k]
        j = pj[k]
        jj = j if j < n_real else src[j - n_real]
        for a in range(d):
            s = 0.0
            for b in range(d):
                s += (bmat[i, a, b] + bmat[jj, a, b]) * ee[b, k]
            a_vec[a, k] = 0.5 * ff[k] * s
    return a_vec


@njit(cache=True)
def pair_vectors_plain(ee, ff):
    """A_ij = grad_i W_ij = F_ij e_ij (no renormalisation)."""
    d = ee.shape[0]
    npairs = ee.shape[1]
    a_vec = np.empty((d, npairs))
    for k in range(npairs):
        for a in range(d):
            a_vec[a, k] = ff[k] * ee[a, k]
    return a_vec
