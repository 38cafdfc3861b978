"""Mirror-particle walls and symmetry planes (docs/METHOD.md §3.2).

A wall is a plane: a point, an inward unit normal n (pointing into the
fluid) and a velocity u_w. Every fluid particle closer than the kernel
support to a wall gets a ghost: its mirror image x_g = x_i - 2 delta n
(delta = (x_i - p_w).n), same volume, mass and density, normal velocity
reversed relative to the wall (slip): u_g = u_i - 2 ((u_i - u_w).n) n.
Near a corner of two non-parallel walls the particle is also mirrored through
both (corner, or in 3D edge, ghost); in 3D near a vertex of three mutually
non-parallel walls, through all three (vertex ghost: for a box, the point
reflection through the vertex). With gravity the ghost pressure is
extrapolated hydrostatically, p_g = p_i + rho_i g.(x_g - x_i), so that a fluid
at rest on a wall stays at rest. A symmetry plane is a slip wall.

"Closer than the kernel support" is delta < 2 h_max (h_max over all fluid
particles), for each wall a ghost is mirrored through.

The stage does this in two steps, so that the ghost list can live as long as
the Verlet list (neighbours.py): ``ghost_list`` lists the ghosts of every
particle closer than a (larger) cut at the build; ``update_ghosts`` computes
their state at every stage and flags the ones that exist now (delta < 2 h_max
for each of their walls). ``with_ghosts`` does both at once.

Wall table layout: walls[w, WALL_POINT], walls[w, WALL_NORMAL], walls[w,
WALL_VELOCITY], each a d-vector: shape (n_wall, 3, d).
"""
from collections import namedtuple

import numpy as np
from numba import njit

from sphimpact.physics.eos import RHO0, C0, GAMMA, PREF, eos_density, eos_sound_speed
from sphimpact.physics.kernels import SUPPORT

WALL_POINT, WALL_NORMAL, WALL_VELOCITY = 0, 1, 2   # rows of a wall in the wall table
MAX_MIRRORS = 3       # vertex ghosts (3D); a ghost is mirrored through <= d walls
PARALLEL_DOT = 0.999  # |n_a . n_b| above this: parallel walls, no combined ghost

#: The ghost fields ``update_ghosts`` reads and writes; the engine's
#: neighbour list (engine/state.py NeighbourList) has the same fields.
GhostState = namedtuple("GhostState", ["g_src", "g_walls", "g_omega", "g_rho", "g_p", "g_c",
                                       "g_h", "g_x", "g_u", "g_v0", "g_active"])


@njit(cache=True)
def _mirror(xv, uv, vv, walls, w, d):
    """Mirror a position and two velocities (u and v0) through wall w."""
    delta = 0.0
    un = 0.0
    vn = 0.0
    for a in range(d):
        nrm = walls[w, WALL_NORMAL, a]
        delta += (xv[a] - walls[w, WALL_POINT, a]) * nrm
        un += (uv[a] - walls[w, WALL_VELOCITY, a]) * nrm
        vn += (vv[a] - walls[w, WALL_VELOCITY, a]) * nrm
    for a in range(d):
        nrm = walls[w, WALL_NORMAL, a]
        xv[a] -= 2.0 * delta * nrm
        uv[a] -= 2.0 * un * nrm
        vv[a] -= 2.0 * vn * nrm


@njit(cache=True)
def _distance(x, i, walls, w, d):
    delta = 0.0
    for a in range(d):
        delta += (x[a, i] - walls[w, WALL_POINT, a]) * walls[w, WALL_NORMAL, a]
    return delta


@njit(cache=True)
def _parallel(walls, w1, w2, d):
    dot = 0.0
    for a in range(d):
        dot += walls[w1, WALL_NORMAL, a] * walls[w2, WALL_NORMAL, a]
    return abs(dot) > PARALLEL_DOT


@njit(cache=True)
def ghost_list(x, cut, walls):
    """(src, mirror walls) of every ghost of the particles closer than cut to
    their walls: src (ng,), walls (ng, 3) padded with -1. Per particle, per
    wall w: the mirror through w, then the corner mirrors (w, w2) with w2 > w
    (2D, 3D), each followed by its vertex mirrors (w, w2, w3) (3D)."""
    d = x.shape[0]
    n = x.shape[1]
    nw = walls.shape[0]
    near = np.empty(nw, np.bool_)
    src = np.empty(0, np.int64)
    gw = np.empty((0, MAX_MIRRORS), np.int64)
    for fill in range(2):      # count, then write
        g = 0
        for i in range(n):
            for w in range(nw):
                near[w] = _distance(x, i, walls, w, d) < cut
            for w in range(nw):
                if not near[w]:
                    continue
                if fill:
                    src[g] = i
                    gw[g, 0] = w
                    gw[g, 1] = -1
                    gw[g, 2] = -1
                g += 1
                if d < 2:
                    continue
                for w2 in range(w + 1, nw):
                    if not near[w2] or _parallel(walls, w, w2, d):
                        continue
                    if fill:
                        src[g] = i
                        gw[g, 0] = w
                        gw[g, 1] = w2
                        gw[g, 2] = -1
                    g += 1
                    if d < 3:
                        continue
                    for w3 in range(w2 + 1, nw):
                        if (not near[w3] or _parallel(walls, w, w3, d)
                                or _parallel(walls, w2, w3, d)):
                            continue
                        if fill:
                            src[g] = i
                            gw[g, 0] = w
                            gw[g, 1] = w2
                            gw[g, 2] = w3
                        g += 1
        if not fill:
            src = np.empty(g, np.int64)
            gw = np.empty((g, MAX_MIRRORS), np.int64)
    return src, gw


@njit(cache=True)
def ghost_positions(x, walls, src, gw):
    """Mirror positions (d, ng) of the listed ghosts."""
    d = x.shape[0]
    ng = src.shape[0]
    xg = np.empty((d, ng))
    xv = np.empty(d)
    uv = np.zeros(d)
    vv = np.zeros(d)
    for g in range(ng):
        i = src[g]
        for a in range(d):
            xv[a] = x[a, i]
        for s in range(MAX_MIRRORS):
            if gw[g, s] >= 0:
                _mirror(xv, uv, vv, walls, gw[g, s], d)
        for a in range(d):
            xg[a, g] = xv[a]
    return xg


@njit(cache=True)
def update_ghosts(x, v0, u, omega, rho, p, c, h, phase, eos, walls, gvec, nl, cut):
    """State of the ghosts listed in nl (g_src, g_walls; a GhostState or the
    engine's NeighbourList) for
    the current fluid state: g_x, g_u, g_v0 mirrored; g_omega, g_rho, g_p,
    g_c, g_h of the source (pressure extrapolated hydrostatically with
    gravity); g_active[g] = 1 when the ghost exists now (its source closer
    than cut to each of its walls), else 0 (state not set)."""
    d = x.shape[0]
    src = nl.g_src
    gw = nl.g_walls
    gact = nl.g_active
    ng = src.shape[0]
    xv = np.empty(d)
    uv = np.empty(d)
    vv = np.empty(d)
    has_g = False
    for a in range(d):
        if gvec[a] != 0.0:
            has_g = True
    xg = nl.g_x
    ug = nl.g_u
    v0g = nl.g_v0
    for g in range(ng):
        i = src[g]
        act = 1
        for s in range(MAX_MIRRORS):
            w = gw[g, s]
            if w >= 0 and not _distance(x, i, walls, w, d) < cut:
                act = 0
        gact[g] = act
        if act == 0:
            continue
        for a in range(d):
            xv[a] = x[a, i]
            uv[a] = u[a, i]
            vv[a] = v0[a, i]
        for s in range(MAX_MIRRORS):
            if gw[g, s] >= 0:
                _mirror(xv, uv, vv, walls, gw[g, s], d)
        for a in range(d):
            xg[a, g] = xv[a]
            ug[a, g] = uv[a]
            v0g[a, g] = vv[a]
        nl.g_omega[g] = omega[i]
        nl.g_h[g] = h[i]
        if has_g:
            # hydrostatic extrapolation of the pressure into the wall
            ph = phase[i]
            dp = 0.0
            for a in range(d):
                dp += rho[i] * gvec[a] * (xv[a] - x[a, i])
            pg = p[i] + dp
            rg = eos_density(pg, eos[ph, RHO0], eos[ph, C0], eos[ph, GAMMA], eos[ph, PREF])
            nl.g_p[g] = pg
            nl.g_rho[g] = rg
            nl.g_c[g] = eos_sound_speed(rg, eos[ph, RHO0], eos[ph, C0], eos[ph, GAMMA])
        else:
            nl.g_p[g] = p[i]
            nl.g_rho[g] = rho[i]
            nl.g_c[g] = c[i]


@njit(cache=True)
def ghost_states(src, gw, d):
    """A GhostState for the ghosts (src, gw) with uninitialised state arrays."""
    ng = src.shape[0]
    return GhostState(src, gw, np.empty(ng), np.empty(ng), np.empty(ng), np.empty(ng),
                      np.empty(ng), np.empty((d, ng)), np.empty((d, ng)), np.empty((d, ng)),
                      np.empty(ng, np.int8))


@njit(cache=True)
def with_ghosts(x, v0, u, omega, m, rho, p, c, h, phase, eos, walls, gvec):
    """Extended particle set: the n fluid particles followed by their ghosts
    (those that exist now: delta < 2 h_max).

    Returns (xe, v0e, ue, omegae, me, rhoe, pe, ce, he, phasee, src) where
    src[g] is the fluid particle that ghost n + g mirrors."""
    d = x.shape[0]
    n = x.shape[1]
    hmax = 0.0
    for i in range(n):
        if h[i] > hmax:
            hmax = h[i]
    cut = SUPPORT * hmax
    src, gw = ghost_list(x, cut, walls)
    ng = src.shape[0]
    gl = ghost_states(src, gw, d)
    update_ghosts(x, v0, u, omega, rho, p, c, h, phase, eos, walls, gvec, gl, cut)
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
    for g in range(ng):
        k = n + g
        i = src[g]
        for a in range(d):
            xe[a, k] = gl.g_x[a, g]
            ue[a, k] = gl.g_u[a, g]
            v0e[a, k] = gl.g_v0[a, g]
        omegae[k] = gl.g_omega[g]
        me[k] = m[i]
        rhoe[k] = gl.g_rho[g]
        pe[k] = gl.g_p[g]
        ce[k] = gl.g_c[g]
        he[k] = gl.g_h[g]
        phasee[k] = phase[i]
    return xe, v0e, ue, omegae, me, rhoe, pe, ce, he, phasee, src


@njit(cache=True)
def wall_standoff(x, omega, walls, fraction, v0):
    """The ALE wall standoff (docs/METHOD.md §3.2, ``numerics.wall_standoff``):
    within delta_s = fraction * dx_i (dx_i = omega_i^(1/d)) of a wall, the
    part of the transport velocity v0_i that approaches the wall is scaled by
    delta / delta_s,

        (v0_i - u_w).n  <-  (delta / delta_s) (v0_i - u_w).n     if it is < 0,

    so that a particle slows down exponentially as it nears the plane and
    never reaches it (delta(t) ~ exp(-|u_n| t / delta_s)); the fluid's own
    velocity u is untouched and every ALE term is kept (the particle's
    volume still follows the Riemann faces, so an approach the positions do
    not make becomes compression: the wall's star pressure p + rho c u_n).
    Every row (halo rows too: each depends on its own state only)."""
    d = x.shape[0]
    n = v0.shape[1]
    for i in range(n):
        ds = fraction * omega[i] ** (1.0 / d)
        for w in range(walls.shape[0]):
            delta = 0.0
            vn = 0.0
            for a in range(d):
                nrm = walls[w, WALL_NORMAL, a]
                delta += (x[a, i] - walls[w, WALL_POINT, a]) * nrm
                vn += (v0[a, i] - walls[w, WALL_VELOCITY, a]) * nrm
            if vn < 0.0 and delta < ds:
                f = delta / ds if delta > 0.0 else 0.0
                for a in range(d):
                    v0[a, i] -= (1.0 - f) * vn * walls[w, WALL_NORMAL, a]


@njit(cache=True)
def reflect_at_walls(x, m, q, n, walls):
    """Specular reflection of the particles [0, n) (positions x, masses m,
    momenta q, views of the packed state) that a step carried behind a wall
    (docs/METHOD.md §3.2): the position is mirrored back into the fluid and
    the normal momentum relative to the wall, if it still points out,
    reversed (an elastic collision: the wall takes the impulse). A safeguard,
    not the wall model: the mirror ghosts' normal force on a particle
    vanishes as it reaches the plane (the pair gradient of its own mirror goes
    to zero with the distance, its neighbours' mirrored pairs cancel theirs),
    so a light particle shoved against a wall, e.g. the last gas particle of a
    film under an impacting crest, can be carried through. Returns how many
    reflections were made."""
    d = x.shape[0]
    count = 0
    for i in range(n):
        for w in range(walls.shape[0]):
            delta = 0.0
            qn = 0.0
            for a in range(d):
                nrm = walls[w, WALL_NORMAL, a]
                delta += (x[a, i] - walls[w, WALL_POINT, a]) * nrm
                qn += (q[a, i] - m[i] * walls[w, WALL_VELOCITY, a]) * nrm
            if delta < 0.0:
                count += 1
                for a in range(d):
                    nrm = walls[w, WALL_NORMAL, a]
                    x[a, i] -= 2.0 * delta * nrm
                    if qn < 0.0:
                        q[a, i] -= 2.0 * qn * nrm
    return count


@njit(cache=True)
def ghost_slopes(k, i, js, q, ee, grad, rho, gvec, gwalls, wtab, sl, sg, wk):
    """[wall_muscl] The slopes grad phi . e_k of pair k = (fluid i, ghost q of
    particle js): sl of i, sg of the ghost, for phi = (p, u_0, .., u_{d-1}).

    The ghost's field is its source's mirrored (update_ghosts): x_g = M x +
    b with M the product of its reflections R = I - 2 n n^T, u_g = M u + const,
    p_g = p + rho_s g.(x_g - x_s) (hydrostatic with gravity), so
        grad p_g = M (grad p_s - rho_s g) + rho_s g,    grad u_g = M (grad u_s) M^T,
    and grad p_g . e = (grad p_s - rho_s g).(M^T e) + rho_s g.e,
    (grad u_g) e = M ((grad u_s)(M^T e)). wk: (2, d) work vectors."""
    d = sg.shape[0] - 1
    em = wk[0]
    tv = wk[1]
    for a in range(d):
        em[a] = ee[a, k]
    for sm in range(gwalls.shape[1] - 1, -1, -1):      # M^T e: the last mirror first
        w = gwalls[q, sm]
        if w >= 0:
            reflect(em, wtab, w, d)
    s = 0.0
    t = 0.0
    gs = 0.0
    for a in range(d):
        s += grad[i, 0, a] * ee[a, k]
        t += (grad[js, 0, a] - rho[js] * gvec[a]) * em[a]
        gs += gvec[a] * ee[a, k]
    sl[0] = s
    sg[0] = t + rho[js] * gs
    for b in range(d):
        s = 0.0
        t = 0.0
        for a in range(d):
            s += grad[i, 1 + b, a] * ee[a, k]
            t += grad[js, 1 + b, a] * em[a]
        sl[1 + b] = s
        tv[b] = t
    for sm in range(gwalls.shape[1]):                   # M t: the first mirror first
        w = gwalls[q, sm]
        if w >= 0:
            reflect(tv, wtab, w, d)
    for b in range(d):
        sg[1 + b] = tv[b]


@njit(cache=True)
def reflect(v, wtab, w, d):
    """A free vector v <- R_w v = v - 2 (v.n) n, n the normal of wall w."""
    vn = 0.0
    for a in range(d):
        vn += v[a] * wtab[w, WALL_NORMAL, a]
    for a in range(d):
        v[a] -= 2.0 * vn * wtab[w, WALL_NORMAL, a]
