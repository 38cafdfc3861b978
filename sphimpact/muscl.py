"""MUSCL reconstruction (Van Leer 1979) on primitive variables, per pair,
within one phase (PHYSICS.md §2).

    Delta = phi_j - phi_i,  s_i = grad phi_i . (x_j - x_i),  s_j = grad phi_j . (x_j - x_i)
    phi_L = phi_i + 1/2 lim(s_i, Delta),   phi_R = phi_j - 1/2 lim(s_j, Delta)

Variables: pressure and every velocity component. Gradients are
renormalised with the same-phase correction matrix (renormalisation.py) and
summed over same-phase neighbours and same-phase wall ghosts only.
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
def primitive_gradients(pi, pj, rr, ee, ff, phasee, omegae, pe, ue, bsame, n_real):
    """grad of (p, u_0, .., u_{d-1}) for each fluid particle: (n_real, 1 + d, d).

    grad phi_i = B_i sum_j omega_j (phi_j - phi_i) grad_i W_ij over same-phase j."""
    d = ee.shape[0]
    nv = 1 + d
    g = np.zeros((n_real, nv, d))
    dphi = np.empty(nv)
    for k in range(pi.shape[0]):
        i = pi[k]
        j = pj[k]
        if phasee[i] != phasee[j]:
            continue
        dphi[0] = pe[j] - pe[i]
        for a in range(d):
            dphi[1 + a] = ue[a, j] - ue[a, i]
        # i: omega_j dphi F e ; j: omega_i (phi_i - phi_j)(-F e) = omega_i dphi F e
        for v in range(nv):
            for a in range(d):
                t = dphi[v] * ff[k] * ee[a, k]
                g[i, v, a] += omegae[j] * t
                if j < n_real:
                    g[j, v, a] += omegae[i] * t
    out = np.zeros((n_real, nv, d))
    for i in range(n_real):
        for v in range(nv):
            for a in range(d):
                s = 0.0
                for b in range(d):
                    s += bsame[i, a, b] * g[i, v, b]
                out[i, v, a] = s
    return out
