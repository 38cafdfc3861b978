"""Mirror-particle walls and symmetry planes (PHYSICS.md §2, "Walls").

A wall is a plane: a point, an inward unit normal n (pointing into the
fluid) and a velocity u_w. Every fluid particle closer than the kernel
support to a wall gets a ghost: its mirror image x_g = x_i - 2 delta n
(delta = (x_i - p_w).n), same volume, mass and density, normal velocity
reversed relative to the wall (slip): u_g = u_i - 2 ((u_i - u_w).n) n.
Near a corner of two walls the particle is mirrored through both (corner
ghost). With gravity the ghost pressure is extrapolated hydrostatically,
p_g = p_i + rho_i g.(x_g - x_i), so that a fluid at rest on a wall stays at
rest. A symmetry plane is a slip wall.

Wall table layout: walls[w, 0] = point, walls[w, 1] = normal, walls[w, 2] = velocity,
each a d-vector: shape (n_wall, 3, d).
"""
import numpy as np
from numba import njit

from .eos import RHO0, C0, GAMMA, PREF, eos_density, eos_sound_speed
from .kernels import SUPPORT


@njit(cache=True)
def _mirror(xv, uv, vv, walls, w, d):
    """Mirror a position and two velocities (u and v0) through wall w."""
    delta = 0.0
    un = 0.0
    vn = 0.0
    for a in range(d):
        nrm = walls[w, 1, a]
        delta += (xv[a] - walls[w, 0, a]) * nrm
        un += (uv[a] - walls[w, 2, a]) * nrm
        vn += (vv[a] - walls[w, 2, a]) * nrm
    for a in range(d):
        nrm = walls[w, 1, a]
        xv[a] -= 2.0 * delta * nrm
        uv[a] -= 2.0 * un * nrm
        vv[a] -= 2.0 * vn * nrm


@njit(cache=True)
def _distance(x, i, walls, w, d):
    delta = 0.0
    for a in range(d):
        delta += (x[a, i] - walls[w, 0, a]) * walls[w, 1, a]
    return delta


@njit(cache=True)
def _ghost_sources(x, h, walls):
    """Pass 1: list (source particle, wall a, wall b or -1) of every ghost."""
    d = x.shape[0]
    n = x.shape[1]
    nw = walls.shape[0]
    hmax = h.max()
    cut = SUPPORT * hmax
    cap = 4 * n * (nw + 1)
    src = np.empty(cap, np.int64)
    wa = np.empty(cap, np.int64)
    wb = np.empty(cap, np.int64)
    g = 0
    for i in range(n):
        for w in range(nw):
            dw = _distance(x, i, walls, w, d)
            if dw < cut:
                src[g] = i
                wa[g] = w
                wb[g] = -1
                g += 1
                for w2 in range(w + 1, nw):
                    # corner ghost: mirror through both walls (non-parallel walls only)
                    dot = 0.0
                    for a in range(d):
                        dot += walls[w, 1, a] * walls[w2, 1, a]
                    if abs(dot) > 0.999:
                        continue
                    if _distance(x, i, walls, w2, d) < cut:
                        src[g] = i
                        wa[g] = w
                        wb[g] = w2
                        g += 1
    return src[:g], wa[:g], wb[:g]


@njit(cache=True)
def with_ghosts(x, v0, u, omega, m, rho, p, c, h, phase, eos, walls, gvec):
    """Extended particle set: the n fluid particles followed by their ghosts.

    Returns (xe, v0e, ue, omegae, me, rhoe, pe, ce, he, phasee, src) where
    src[g] is the fluid particle that ghost n + g mirrors."""
    d = x.shape[0]
    n = x.shape[1]
    src, wa, wb = _ghost_sources(x, h, walls)
    ng = src.shape[0]
    ne = n + ng
    xe = np.empty((d, ne))
    v0e = np.empty((d, ne))
    ue = np.empty((d, ne))
    omegae = np.empty(ne)
    me = np.empty(ne)
    rhoe = np.empty(ne)
    pe = np.empty(ne)
    ce = np.empty(ne)
    he = np.empty(ne)
    phasee = np.empty(ne, np.int64)
    xe[:, :n] = x
    v0e[:, :n] = v0
    ue[:, :n] = u
    omegae[:n] = omega
    me[:n] = m
    rhoe[:n] = rho
    pe[:n] = p
    ce[:n] = c
    he[:n] = h
    phasee[:n] = phase
    xv = np.empty(d)
    uv = np.empty(d)
    vv = np.empty(d)
    has_g = False
    for a in range(d):
        if gvec[a] != 0.0:
            has_g = True
    for g in range(ng):
        i = src[g]
        k = n + g
        for a in range(d):
            xv[a] = x[a, i]
            uv[a] = u[a, i]
            vv[a] = v0[a, i]
        _mirror(xv, uv, vv, walls, wa[g], d)
        if wb[g] >= 0:
            _mirror(xv, uv, vv, walls, wb[g], d)
        for a in range(d):
            xe[a, k] = xv[a]
            ue[a, k] = uv[a]
            v0e[a, k] = vv[a]
        omegae[k] = omega[i]
        me[k] = m[i]
        he[k] = h[i]
        ph = phase[i]
        phasee[k] = ph
        if has_g:
            # hydrostatic extrapolation of the pressure into the wall
            dp = 0.0
            for a in range(d):
                dp += rho[i] * gvec[a] * (xv[a] - x[a, i])
            pg = p[i] + dp
            rg = eos_density(pg, eos[ph, RHO0], eos[ph, C0], eos[ph, GAMMA], eos[ph, PREF])
            pe[k] = pg
            rhoe[k] = rg
            ce[k] = eos_sound_speed(rg, eos[ph, RHO0], eos[ph, C0], eos[ph, GAMMA])
        else:
            pe[k] = p[i]
            rhoe[k] = rho[i]
            ce[k] = c[i]
    return xe, v0e, ue, omegae, me, rhoe, pe, ce, he, phasee, src
