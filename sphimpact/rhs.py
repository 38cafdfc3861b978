"""One right-hand-side evaluation L(Y) (PHYSICS.md §2), assembled from the
active effects, and the compiled stepper that runs it.

    1. primitives rho, u, p, c, h from Y = (x, omega, m, q)
    2. [rebuild the Verlet list when it may have become incomplete]
       [walls] mirror ghosts of the listed ghosts
       pair geometry r, e, F of the listed pairs inside the support
    3. [muscl] same-phase correction matrices and gradients (one pass);
       [renormalization] correction matrices B_i and A_ij
    4. pair loops: same phase; [interface] two phases; [walls] wall ghosts
    5. [gravity] body force m g
    [shifting] transport velocity v0 = u + du (shifting.py) after step 2;
    at the first stage of each step the kernel-sum filling ratio (shifting.py)

Effects on demand: ``stepper(effects)`` builds the stepper of one effect set.
The effects are frozen constants of its code, so a branch on an absent effect
is removed before compilation (numba's dead-branch pruning): no per-pair
branch, no array, and none of its loops is compiled. Each effect set is
compiled once (and cached on disk).

The stepper has two modes: MODE_ADVANCE runs RK steps (integrator.py) with
probes and diagnostics after each step; MODE_RHS evaluates L(y) once into dy.
The stage code exists once. The neighbour state (neighbours.py) and the work
arrays (``workspace``) are passed in, so a stage allocates nothing; the
neighbour state is returned, to be passed to the next call.

``rhs`` (the stage for a switch array ``sw``) runs the same code as plain
Python around the compiled pieces (``stepper(..).py_func``): every effect set
can be evaluated without compiling a stepper for it (tests).
"""
from functools import lru_cache

import numpy as np
from numba import get_num_threads, njit

from . import fluxes as F
from .fluxes import ACOUSTIC
from .diagnostics import DT_COLLAPSE, record
from .eos import primitives
from .integrator import rk_update, stage_state, time_step
from .kernels import SUPPORT
from .muscl import apply_correction, same_phase_sums_fluid, same_phase_sums_wall
from .neighbours import (G_C, G_H, G_OMEGA, G_P, G_RHO, G_U, G_V0, G_X, VERLET_SKIN,
                         build_neighbour_state, dim_tag, empty_neighbour_state,
                         fluid_pair_geometry, verlet_check, wall_pair_geometry)
from .shifting import kernel_sums, phase_speed_max, shifting_velocity
from .threads import (reduce_particles, reduce_rows, same_phase_threaded, sums_threaded,
                      thread_buffers, thread_count)
from .renormalisation import (invert_moments, moments_fluid, moments_wall,
                              pair_vectors_fluid, pair_vectors_plain_range,
                              pair_vectors_wall)
from .walls import ghost_list, ghost_positions, update_ghosts

# Layout of the effect switches (int64 array ``sw``).
(SW_WALLS, SW_RENORM, SW_MUSCL, SW_INTERFACE, SW_GRAVITY, SW_SAME_VARIANT, SW_RIEMANN,
 SW_SHIFTING) = range(8)
N_SWITCHES = 8

MODE_ADVANCE, MODE_RHS = 0, 1

# Slots of the workspace tuple used outside the stepper (Engine, the MPI driver
# of decomposition.py): the RK stage derivatives and stage state, the kernel
# sums and their minimum of the last evaluation, the shifted transport velocity.
WS_KS, WS_YSTAGE, WS_FILL, WS_FILLMIN, WS_V0 = 8, 9, 11, 12, 13


@njit(cache=True)
def _body_force(m, gvec, dq):
    d = dq.shape[0]
    for a in range(d):
        if gvec[a] != 0.0:
            for i in range(m.shape[0]):
                dq[a, i] += m[i] * gvec[a]


@njit(cache=True)
def _copy3(a, b):
    """b = a (3D arrays of one shape)."""
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            for k in range(a.shape[2]):
                b[i, j, k] = a[i, j, k]


@njit(cache=True)
def _start_derivative(v0, dy):
    """dy = 0 except dx/dt = v0."""
    d = v0.shape[0]
    for r in range(dy.shape[0]):
        for i in range(dy.shape[1]):
            dy[r, i] = v0[r, i] if r < d else 0.0


def workspace(d, n, n_stages, n_col, renorm, muscl, prim=None, shifting=False):
    """Work arrays of the stepper: primitives (rho, u, p, c, h), the
    correction matrices (renormalisation, MUSCL) and gradients (MUSCL), the RK
    stage derivatives and state, the diagnostics column (n_col - 3 values:
    buf rows 2 .. n_col - 2; the last row is the filling ratio), the kernel
    sums and their minimum, and the shifting work arrays (transport velocity,
    concentration gradient, interface flag), the per-thread outputs of the
    threaded pair loops (threads.py). Arrays of absent effects are empty."""
    if prim is None:
        prim = (np.empty(n), np.empty((d, n)), np.empty(n), np.empty(n), np.empty(n))
    nb = n if renorm else 0
    nm = n if muscl else 0
    ns = n if shifting else 0
    return prim + (np.empty((nb, d, d)), np.empty((nm, d, d)), np.empty((nm, 1 + d, d)),
                   np.empty((n_stages, 2 * d + 2, n)), np.empty((2 * d + 2, n)),
                   np.empty(max(n_col - 3, 0)), np.empty(n), np.full(1, np.nan),
                   np.zeros((d, ns)), np.empty((d, ns)), np.empty(ns, np.int8)) + \
        thread_buffers(d, n, muscl)


@lru_cache(maxsize=None)
def stepper(walls, renorm, muscl, interface, gravity, same_variant, riemann, shifting=0):
    """The compiled stepper of one effect set (ints, as in the switch array)."""
    WALLS = int(walls)
    RENORM = int(renorm)
    MUSCL = int(muscl)
    INTERFACE = int(interface)
    GRAVITY = int(gravity)
    SAME = int(same_variant)
    RIEMANN = int(riemann)
    SHIFTING = int(shifting)

    @njit(cache=True)
    def kernel(mode, y, t, t_end, t_stop, dt_min, cfl, grav, rk_a, rk_b, phase, eos, wtab,
               gvec, eta, probe_pts, iprobe, lo, hi, shift, umax, nthr, buf, nstep, nl, ws, dy, dtag):
        """MODE_ADVANCE: RK steps from t until t >= t_stop (the last step cut
        to land on t_end) or buf is full; after each step the probes and
        diagnostics go into column nstep of buf (rows: t, dt, record()).
        MODE_RHS: dy = L(y) (t, buf, ... unused; nstep is the RK stage of the
        evaluation: the kernel sums are computed at stage 0 only). dtag: an array of ndim d
        (neighbours.dim_tag), so that the kernel and its pair loops are
        compiled for one dimension. shift: the shifting coefficient; umax: the
        largest speed per phase for it (empty: computed here from the state;
        under MPI the all-rank maximum, decomposition.py); nthr: the
        threads of the threaded pair loops (numba.get_num_threads()).
        The filling ratio of the state at the start of each step goes into the
        last row of buf (column nstep before the step); in MODE_RHS into ws.

        Returns (t, nstep, status, bad_particle, n_pairs, nl)."""
        d = dtag.ndim
        (rho, u, p, c, h, ball, bsame, grad, ks, ystage, col, fill, fillmin, v0s, sgrad,
         sflag, tbuf, tbm, tbg) = ws
        nphase = eos.shape[0]
        uk = np.zeros(nphase)   # U_k of shifting (shifting.phase_speed_max)
        nopden = np.zeros(0)    # record(): Shepard ratios, not partial sums
        k0 = np.int64(0)   # (a literal 0 would compile a second version of each callee)
        npairs = 0
        status = 0
        bad = -1
        primitives(y, phase, eos, eta, rho, u, p, c, h)
        cap = buf.shape[1]
        nstage = 1 if mode == MODE_RHS else rk_b.shape[0]
        dt = 0.0
        while True:
            if mode == MODE_ADVANCE:
                if not (t < t_stop and t < t_end * (1.0 - 1e-12) and nstep + 1 < cap):
                    break
                if SHIFTING:
                    dt = time_step(h, c, u, v0s, cfl, grav)
                else:
                    dt = time_step(h, c, u, u, cfl, grav)
                if dt < dt_min:
                    status = DT_COLLAPSE
                    break
                if t + dt > t_end:
                    dt = t_end - t
            for s in range(nstage):
                if mode == MODE_RHS:
                    ys = y
                    out = dy
                else:
                    out = ks[s]
                    ys = y
                    if s > 0:
                        stage_state(y, ks, rk_a, s, dt, ystage)
                        ys = ystage
                if s > 0:
                    primitives(ys, phase, eos, eta, rho, u, p, c, h)
                # ---------------- one stage: out = L(ys) ----------------
                x = ys[:d]
                omega = ys[d]
                m = ys[d + 1]
                v0 = u  # Lagrangian transport velocity ([shifting] adds du below)
                valid, hmin, hmax = verlet_check(x, h, nl)
                if not valid:
                    # ghosts of every particle that can come within 2 h_max of
                    # a wall before the list expires (the bound of the pairs,
                    # neighbours.py), and the candidate pairs within the skin
                    skin = VERLET_SKIN * hmin
                    gsrc, gw = ghost_list(x, SUPPORT * hmax + skin, wtab)
                    xg = ghost_positions(x, wtab, gsrc, gw)
                    ncand = nl[3].shape[1]
                    nl = build_neighbour_state(x, h, phase, gsrc, gw, xg, skin,
                                               ncand + ncand // 4, nl[4][5] + 1)
                cij = nl[3]
                cb = nl[4]
                gsrc = nl[5]
                gw = nl[6]
                gph = nl[7]
                pi = nl[8][0]
                pj = nl[8][1]
                rr = nl[9][0]
                ff = nl[9][1]
                ee = nl[10][0]
                av = nl[10][1]
                gs = nl[11]
                gv = nl[12]
                gact = nl[13]
                k_s = fluid_pair_geometry(cij, cb[0], cb[1], x, h, pi, pj, rr, ee, ff, k0, dtag)
                k_ws = k_s
                k_w = k_s
                if WALLS:
                    update_ghosts(x, v0, u, omega, rho, p, c, h, phase, eos, wtab, gvec,
                                  gsrc, gw, SUPPORT * hmax, gs, gv, gact)
                    k_ws = wall_pair_geometry(cij, cb[1], cb[2], x, h, gv[G_X], gs[G_H], gact,
                                              pi, pj, rr, ee, ff, k_s, dtag)
                    k_w = wall_pair_geometry(cij, cb[2], cb[3], x, h, gv[G_X], gs[G_H], gact,
                                             pi, pj, rr, ee, ff, k_ws, dtag)
                k_m = fluid_pair_geometry(cij, cb[3], cb[4], x, h, pi, pj, rr, ee, ff, k_w, dtag)
                npairs = k_m
                if s == 0 and (mode == MODE_ADVANCE or nstep == 0):
                    fillmin[0] = kernel_sums(k_s, k_w, k_m, pi, pj, rr, h, omega, gs[G_H],
                                             gs[G_OMEGA], fill, dtag)
                    if mode == MODE_ADVANCE:
                        buf[buf.shape[0] - 1, nstep] = fillmin[0]
                if SHIFTING:
                    if umax.shape[0] == 0:
                        phase_speed_max(u, phase, uk)
                    else:
                        uk[:] = umax
                    shifting_velocity(k_s, k_ws, k_w, k_m, pi, pj, rr, ee, ff, h, omega,
                                      gs[G_H], gs[G_OMEGA], u, phase, uk, shift, sgrad,
                                      sflag, v0s, dtag)
                    v0 = v0s
                    if WALLS:   # the ghosts' transport velocity mirrors the shifted one
                        update_ghosts(x, v0, u, omega, rho, p, c, h, phase, eos, wtab, gvec,
                                      gsrc, gw, SUPPORT * hmax, gs, gv, gact)
                if MUSCL:
                    bsame.fill(0.0)
                    grad.fill(0.0)
                    # threaded over chunks of the same-phase pairs (threads.py)
                    ntm = thread_count(k0, k_s, tbm.shape[0], nthr)
                    if ntm == 1:
                        same_phase_sums_fluid(k0, k_s, pi, pj, rr, ee, ff, omega, p, u, bsame,
                                              grad, dtag)
                    else:
                        sums_threaded(ntm, tbm, tbg, k0, k_s, pi, pj, rr, ee, ff, omega, p, u,
                                      dtag)
                        reduce_particles(tbm, ntm, bsame)
                        reduce_particles(tbg, ntm, grad)
                    if WALLS:
                        same_phase_sums_wall(k_s, k_ws, pi, pj, rr, ee, ff, p, u, gs[G_OMEGA],
                                             gs[G_P], gv[G_U], bsame, grad, dtag)
                if RENORM:
                    if MUSCL:
                        _copy3(bsame, ball)
                    else:
                        ball.fill(0.0)
                        moments_fluid(k0, k_s, pi, pj, rr, ee, ff, omega, ball, dtag)
                        if WALLS:
                            moments_wall(k_s, k_ws, pi, pj, rr, ee, ff, gs[G_OMEGA], ball, dtag)
                    if WALLS:
                        moments_wall(k_ws, k_w, pi, pj, rr, ee, ff, gs[G_OMEGA], ball, dtag)
                    moments_fluid(k_w, k_m, pi, pj, rr, ee, ff, omega, ball, dtag)
                    invert_moments(ball, dtag)
                    pair_vectors_fluid(k0, k_s, pi, pj, ee, ff, ball, av, dtag)
                    if WALLS:
                        pair_vectors_wall(k_s, k_w, pi, pj, ee, ff, ball, gsrc, av, dtag)
                    pair_vectors_fluid(k_w, k_m, pi, pj, ee, ff, ball, av, dtag)
                else:
                    pair_vectors_plain_range(k0, k_m, ee, ff, av, dtag)
                if MUSCL:
                    invert_moments(bsame, dtag)
                    apply_correction(bsame, grad, dtag)
                _start_derivative(v0, out)
                domega = out[d]
                dm = out[d + 1]
                dq = out[d + 2:]
                # the same-phase loop of this effect set (fluxes.same_phase), on one
                # thread or on nts threads over chunks of the pairs (threads.py)
                nts = thread_count(k0, k_s, tbuf.shape[0], nthr)
                if nts == 1:
                    F.same_phase(SAME, k0, k_s, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                 phase, eos, grad, gvec, dm, domega, dq, dtag)
                else:
                    same_phase_threaded(SAME, nts, tbuf, k0, k_s, pi, pj, rr, ee, av, omega,
                                        rho, u, p, c, v0, phase, eos, grad, gvec, dtag)
                    reduce_rows(tbuf, nts, d, out)
                if INTERFACE:
                    if GRAVITY and RIEMANN == ACOUSTIC:
                        F.iface_ac_g(k_w, k_m, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                     phase, omega, rho, u, p, c, v0, phase, eos, gvec,
                                     domega, dq, dtag)
                    elif GRAVITY:
                        F.iface_ex_g(k_w, k_m, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                     phase, omega, rho, u, p, c, v0, phase, eos, gvec,
                                     domega, dq, dtag)
                    elif RIEMANN == ACOUSTIC:
                        F.iface_ac(k_w, k_m, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                   phase, omega, rho, u, p, c, v0, phase, eos, gvec,
                                   domega, dq, dtag)
                    else:
                        F.iface_ex(k_w, k_m, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                   phase, omega, rho, u, p, c, v0, phase, eos, gvec,
                                   domega, dq, dtag)
                if WALLS:
                    if GRAVITY:
                        F.wall_ac_g(k_s, k_w, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                    phase, gs[G_OMEGA], gs[G_RHO], gv[G_U], gs[G_P], gs[G_C],
                                    gv[G_V0], gph, eos, gvec, domega, dq, dtag)
                    else:
                        F.wall_ac(k_s, k_w, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                  phase, gs[G_OMEGA], gs[G_RHO], gv[G_U], gs[G_P], gs[G_C],
                                  gv[G_V0], gph, eos, gvec, domega, dq, dtag)
                if GRAVITY:
                    _body_force(m, gvec, dq)
                # ---------------- end of the stage ----------------
            if mode == MODE_RHS:
                break
            rk_update(y, ks, rk_b, dt)
            t += dt
            nstep += 1
            primitives(y, phase, eos, eta, rho, u, p, c, h)
            status, bad = record(y, phase, eos, rho, p, h, grav, probe_pts, iprobe, lo, hi, col,
                                 nopden)
            buf[0, nstep] = t
            buf[1, nstep] = dt
            for r in range(col.shape[0]):
                buf[2 + r, nstep] = col[r]
            buf[buf.shape[0] - 1, nstep] = np.nan   # filled at the next step's first stage
            if status != 0:
                break
        return t, nstep, status, bad, npairs, nl

    return kernel


def stepper_for(sw):
    """The stepper of a switch array."""
    return stepper(*(int(sw[k]) for k in (SW_WALLS, SW_RENORM, SW_MUSCL, SW_INTERFACE,
                                          SW_GRAVITY, SW_SAME_VARIANT, SW_RIEMANN,
                                          SW_SHIFTING)))


def rhs(y, phase, eos, walls, gvec, eta, sw, rho, u, p, c, h, dy, shift=2.0):
    """Fill dy = dY/dt for the packed state y (and rho, u, p, c, h with the
    primitives); returns the number of interacting pairs. Runs the stage code of
    the stepper as Python around its compiled pieces (fresh neighbour search)."""
    d = (y.shape[0] - 2) // 2
    n = y.shape[1]
    kernel = stepper_for(sw).py_func
    ws = workspace(d, n, 0, 3, bool(sw[SW_RENORM]), bool(sw[SW_MUSCL]), (rho, u, p, c, h),
                   bool(sw[SW_SHIFTING]))
    nl = empty_neighbour_state(d, n)
    out = kernel(MODE_RHS, y, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, np.zeros((1, 1)), np.zeros(1),
                 phase, eos, walls, gvec, eta, np.zeros((0, d)), np.zeros((0, d)), np.zeros(d),
                 np.zeros(d), shift, np.zeros(0), get_num_threads(), np.zeros((3, 1)), 0, nl,
                 ws, dy,
                 dim_tag(d))
    return int(out[4])
