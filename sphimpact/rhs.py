"""One right-hand-side evaluation L(Y) (PHYSICS.md §2), assembled from the
active effects by stage-level switches: an effect that is off is one branch
per stage, never a branch per pair or an array.

    1. primitives rho, u, p, c, h from Y = (x, omega, m, q)
    2. [walls] mirror ghosts; neighbour pairs and their classes
    3. [renormalization] correction matrices B_i and A_ij; [muscl] gradients
    4. pair loops: same phase; [interface] two phases; [walls] wall ghosts
    5. [gravity] body force m g
"""
import numpy as np
from numba import njit

from .eos import primitives
from .fluxes import interface_fluxes, same_phase_fluxes, wall_fluxes
from .muscl import primitive_gradients
from .neighbours import classify_pairs, find_pairs, pair_class_lists
from .renormalisation import (correction_matrices, pair_vectors_plain,
                              pair_vectors_renormalised)
from .walls import with_ghosts

# Layout of the effect switches passed to rhs (int64 array ``sw``).
SW_WALLS, SW_RENORM, SW_MUSCL, SW_INTERFACE, SW_GRAVITY, SW_SAME_VARIANT, SW_RIEMANN = range(7)
N_SWITCHES = 7


@njit(cache=True)
def rhs(y, phase, eos, walls, gvec, eta, sw, rho, u, p, c, h, dy):
    """Fill dy = dY/dt for the packed state y; returns the number of pairs."""
    d = (y.shape[0] - 2) // 2
    n = y.shape[1]
    primitives(y, phase, eos, eta, rho, u, p, c, h)
    x = np.ascontiguousarray(y[:d])
    omega = np.ascontiguousarray(y[d])
    m = np.ascontiguousarray(y[d + 1])
    v0 = u  # Lagrangian transport velocity (shifting would add delta u here)
    if sw[SW_WALLS]:
        xe, v0e, ue, omegae, me, rhoe, pe, ce, he, phasee, src = with_ghosts(
            x, v0, u, omega, m, rho, p, c, h, phase, eos, walls, gvec)
    else:
        xe, v0e, ue, omegae, rhoe, pe, ce, he, phasee = x, v0, u, omega, rho, p, c, h, phase
        src = np.zeros(0, np.int64)
    pi, pj, rr, ee, ff = find_pairs(xe, he, n)
    cls = classify_pairs(pi, pj, phasee, n)
    same, mixed, wall = pair_class_lists(cls)
    if sw[SW_RENORM]:
        bmat = correction_matrices(pi, pj, rr, ee, ff, cls, phasee, omegae, n, False)
        av = pair_vectors_renormalised(pi, pj, ee, ff, bmat, src, n)
    else:
        av = pair_vectors_plain(ee, ff)
    if sw[SW_MUSCL]:
        bsame = correction_matrices(pi, pj, rr, ee, ff, cls, phasee, omegae, n, True)
        grad = primitive_gradients(pi, pj, rr, ee, ff, phasee, omegae, pe, ue, bsame, n)
    else:
        grad = np.zeros((0, 1 + d, d))
    dy[:] = 0.0
    dy[:d] = v0
    domega = dy[d]
    dm = dy[d + 1]
    dq = dy[d + 2:]
    same_phase_fluxes(sw[SW_SAME_VARIANT], same, pi, pj, rr, ee, av, omegae, rhoe, ue, pe,
                      ce, v0e, phasee, eos, grad, gvec, dm, domega, dq)
    if sw[SW_INTERFACE]:
        interface_fluxes(sw[SW_RIEMANN], sw[SW_GRAVITY], mixed, pi, pj, rr, ee, av, omegae,
                         rhoe, ue, pe, ce, v0e, phasee, eos, gvec, domega, dq)
    if sw[SW_WALLS]:
        wall_fluxes(sw[SW_GRAVITY], wall, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e,
                    phasee, eos, gvec, domega, dq)
    if sw[SW_GRAVITY]:
        for a in range(d):
            if gvec[a] != 0.0:
                for i in range(n):
                    dq[a, i] += m[i] * gvec[a]
    return pi.shape[0]
