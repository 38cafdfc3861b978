"""The compiled stepper: one stepping loop (RK stages of engine/integrator.py
over the right-hand side L(Y) of docs/METHOD.md §2), assembled per effect set.

When the Verlet list has expired at a step's first stage, the particles are
re-sorted into cell order before it is rebuilt (engine/neighbours.py
cell_order; ws.order keeps each row's initial index for output), so that the
list pairs nearby rows.

One stage, out = L(ys), effect by effect (physics/effects.py):

    1. primitives rho, u, p, c, h of ys (engine/state.py)
    2. [rebuild the Verlet list when it may have become incomplete] (engine/neighbours.py)
       [walls] mirror ghosts (physics/walls.py), [wall_motion] through the wall
       table at the stage time (physics/wall_motion.py), [spring_wall] at the
       wall's stage state (physics/spring_wall.py)
       pair geometry r, e, F of the listed pairs inside the support
    3. the kernel-sum filling ratio and the void flags at the first stage of a step
       (physics/shifting.py)
       [shifting] transport velocity v0 = u + du (physics/shifting.py), and with
       numerics.wall_standoff its approach to the walls slowed (physics/walls.py)
    4. [muscl] same-phase correction matrices and gradients (physics/muscl.py);
       [renormalization] correction matrices B_i and A_ij (physics/renormalisation.py)
    5. pair loops (physics/fluxes.py): same phase; [interface] two phases; [walls] ghosts
    6. [gravity] body force m g (physics/gravity.py)
    7. [spring_wall] the wall's stage derivative under the force of step 5's
       wall pairs (physics/spring_wall.py); its state is stepped with y's
       [structure] the boundary particles at the structure's stage state (step 2),
       their pairs listed at each build; the fluid-structure pairs, then the
       structure's stage derivative (physics/structure.py); stepped with y's
       [wall_panel] the panel's ghosts carry its velocity (after each ghost update),
       the wall loop sums the force per ghost, the modal loads and the panel's
       stage derivative (physics/wall_panel.py); stepped with y's

Effects on demand: :func:`stepper` builds the stepper of one switch set
(``Switches``, one field per registered effect plus the scheme's
specialisation). The switches are frozen constants of its code, so a branch
on an absent effect is removed before compilation (numba's dead-branch
pruning): no per-pair branch, no array, none of its loops compiled. Each
switch set is compiled once under its own name (sphimpact.jit.variant) and
cached on disk. Adding an effect: one ``if EFFECT:`` hook below.

One stepping loop for every driver. ``kernel(MODE_ADVANCE, ...)`` runs RK
steps from ctl.t until ctl.t_stop (the last step cut to land on t_end), for
at most ctl.budget steps, or until the diagnostics buffer is full (a call
ends between steps: calling again resumes exactly), with the probes and diagnostics of every
step in its column of ``buf``. With ``ctl.sync = 0`` (one process,
engine/assembly.py) it never returns mid-step. With ``ctl.sync = 1`` (one run
over MPI ranks, parallel/decomposition.py) it returns to its driver at the
points of a step that need the other ranks, and the driver calls it again to
resume where it stopped (``ctl.at``, ``ctl.stage``):

    NEED_DT      the local time step is in ctl.dt: the driver takes the
                 all-rank minimum (or re-decomposes and resumes at the step start)
    NEED_HALO    the state of stage ctl.stage is ready on the owned particles:
                 the driver refreshes the halo rows (and, with shifting, the
                 all-rank largest speed per phase in ws.umax)
    NEED_STATE   the step is done: the driver refreshes the halo rows of y
    NEED_RECORD  the local probes and diagnostics are in ws.col (partial
                 sums, ws.pden) and ws.fillmin: the driver reduces them into
                 the step's column of buf and the health status into ctl
    NEED_FORCE   [spring_wall, structure, wall_panel] a stage's pair loops are
                 done: the driver sums the ranks' forces on the spring-mounted wall
                 (par.spring.force), on the structure's boundary particles
                 (par.structure.fb, .total) and the wall panel's modal loads
                 (par.panel.q, .total), the stepper then takes their stage
                 derivatives

``kernel(MODE_RHS, ...)`` evaluates L(y) once into dy (tests, the final
filling ratio); ``kernel(MODE_DT, ...)`` puts the time step of y (over the
owned particles) into ctl.dt: the step's own rule, the only definition of
it. The neighbour list is passed in and returned (rebuilt when needed), so a
stage allocates nothing.
"""
from __future__ import annotations

from collections import namedtuple
from functools import lru_cache

import numpy as np

from sphimpact.engine.diagnostics import DT_COLLAPSE, PAIRS_FULL, record
from sphimpact.engine.neighbours import (C_MIXED, C_SAME, C_WALL_OTHER, C_WALL_SAME,
                                         VERLET_SKIN, build_neighbour_list, cell_order,
                                         fluid_pair_geometry, reorder_particles, verlet_check,
                                         wall_pair_geometry)
from sphimpact.engine.rk import acoustic_time_step, rk_update, stage_state
from sphimpact.engine.state import particle_fields, start_derivative
from sphimpact.engine.threads import (geometry_threaded, kernel_sums_threaded,
                                      pair_vectors_threaded, primitives_on, reduce_particles,
                                      reduce_rows, same_phase_threaded, shifting_threaded,
                                      sums_threaded, thread_count, build_neighbour_list_threaded)
from sphimpact.jit import variant
from sphimpact.physics import fluxes as F
from sphimpact.physics.effects import SWITCH_NAMES, effect_index, key_index
from sphimpact.physics.fluxes import ACOUSTIC
from sphimpact.physics.gravity import body_force, time_step_limit
from sphimpact.physics.kernels import SUPPORT
from sphimpact.physics.muscl import (VANLEER, apply_correction, same_phase_sums_fluid,
                                     same_phase_sums_wall)
from sphimpact.physics.renormalisation import (invert_moments, moments_fluid, moments_wall,
                                               pair_vectors_fluid, pair_vectors_plain_range,
                                               pair_vectors_wall)
from sphimpact.physics.shifting import (kernel_sums, phase_speed_max, shifting_finish,
                                        shifting_gradient_same)
from sphimpact.physics.spring_wall import (probes_with_spring, record_spring, spring_derivative,
                                           spring_time_step, walls_with_spring)
from sphimpact.physics.structure import (list_pairs, place_particles, record_structure,
                                         structure_derivative, structure_pairs,
                                         structure_time_step)
from sphimpact.physics.wall_motion import probes_at, record_motion, walls_at
from sphimpact.physics.wall_panel import (panel_derivative, panel_ghosts, panel_loads,
                                          panel_time_step, record_panel)
from sphimpact.physics.walls import (ghost_list, ghost_positions, reflect_at_walls,
                                     update_ghosts, wall_standoff)

MODE_ADVANCE, MODE_RHS, MODE_DT = 0, 1, 2

KREFLECT = key_index("numerics.wall_reflection")   # their values in par.keys
KSTANDOFF = key_index("numerics.wall_standoff")
KSURFACE = key_index("numerics.shifting_surface")
KLOCALSPEED = key_index("numerics.shifting_local_speed")
WL = effect_index("walls")          # their rows in par.effect_rows
WM = effect_index("wall_motion")
SW = effect_index("spring_wall")
ST = effect_index("structure")
WP = effect_index("wall_panel")

# Where a step is (ctl.at), and what the stepper returns (its first value).
AT_STEP, AT_DT, AT_STAGE, AT_STAGE_READY, AT_UPDATE, AT_RECORD, AT_FORCE = range(7)
DONE, NEED_DT, NEED_HALO, NEED_STATE, NEED_RECORD, NEED_FORCE = range(6)

#: The compiled switches: one per registered effect with a switch (0/1), then the scheme's
#: specialisation: the same-phase loop variant (physics/fluxes.same_phase_variant)
#: and the Riemann solver of the contact loops.
#: Every field defaults to 0 (effect off; first-order acoustic loop), so a
#: switch set built by hand (tests) names only what it switches on.
Switches = namedtuple("Switches", list(SWITCH_NAMES) + ["same_variant", "riemann"],
                      defaults=[0] * (len(SWITCH_NAMES) + 2))

#: The scalar and small-array inputs of a stepper call. ``keys``: the effect
#: keys' values (physics/effects.py KEY_PATHS order: ``keys[key_index(path)]``);
#: ``effect_rows``: per registered effect, the row of its first diagnostics
#: column (-1: none), the ``col`` index being that minus rows.probe.
#: ``motion``: the moving walls (physics/wall_motion.WallMotion; empty without
#: the wall_motion effect), ``walls`` being the wall table at rest; ``spring``:
#: the spring-mounted wall and its state (physics/spring_wall.SpringWall; empty
#: without the spring_wall effect); ``structure``: the elastic structure, its
#: boundary particles and state (physics/structure.Structure; empty without
#: the structure effect); ``panel``: the elastic wall panel and its modal
#: state (physics/wall_panel.Panel; empty without the wall_panel effect).
Params = namedtuple("Params", ["cfl", "grav", "eta", "shift", "rk_a", "rk_b", "eos", "walls",
                               "gvec", "probe_pts", "iprobe", "lo", "hi", "nthr", "rows", "dtag",
                               "keys", "effect_rows", "motion", "spring", "structure", "panel"])


def switches_tag(sw: Switches) -> str:
    """The variant name of a switch set, e.g. stepper_g1w1i1m1r1s0_v6_ac."""
    eff = "".join(f"{name[0]}{int(getattr(sw, name))}" for name in SWITCH_NAMES)
    return f"stepper_{eff}_v{int(sw.same_variant)}_{'ac' if sw.riemann == ACOUSTIC else 'ex'}"


@lru_cache(maxsize=None)
def stepper(sw: Switches):
    """The compiled stepper of one switch set."""
    GRAVITY = int(sw.gravity)
    WALLS = int(sw.walls)
    INTERFACE = int(sw.interface)
    MUSCL = int(sw.muscl)
    RENORM = int(sw.renormalization)
    SHIFTING = int(sw.shifting)
    WALL_MOTION = int(sw.wall_motion)
    SPRING = int(sw.spring_wall)
    STRUCT = int(sw.structure)
    PANEL = int(sw.wall_panel)
    WALL_MUSCL = int(sw.wall_muscl)
    # its wall loop (fluxes.wall_muscl, with a wall panel fluxes.panel_muscl): gravity
    # and the limiter of the same-phase loop
    WMV = F.wall_muscl_variant(GRAVITY, int(sw.same_variant) >= F.same_phase_variant(
        True, VANLEER, 0, False))
    SAME = int(sw.same_variant)
    RIEMANN = int(sw.riemann)

    def kernel(mode, ctl, y, phase, par, nl, ws, buf, dy):
        """See the module docstring. y: the packed particle state (engine/state.py),
        phase its phase ids, par: Params, nl: NeighbourList, ws: Workspace,
        buf: the diagnostics buffer (rows: par.rows), dy: the derivative in
        MODE_RHS. Returns (what the driver must do, the neighbour list)."""
        dtag = par.dtag
        d = dtag.ndim
        eos = par.eos
        rho, u, p, c, h = ws.rho, ws.u, ws.p, ws.c, ws.h
        ks, ystage = ws.ks, ws.ystage
        rows = par.rows
        k0 = np.int64(0)   # (a literal 0 would compile a second version of each callee)
        sync = ctl.sync[0] != 0
        n_own = ctl.n_own[0]
        t = ctl.t[0]
        dt = ctl.dt[0]
        nstep = ctl.step[0]
        last_step = nstep + ctl.budget[0]    # this call's step budget
        s = ctl.stage[0]
        at = ctl.at[0]
        status = 0
        bad = -1
        npairs = ctl.pairs[0]
        need = DONE
        cap = buf.shape[1]
        nstage = 1 if mode == MODE_RHS else par.rk_b.shape[0]
        if mode == MODE_RHS:
            at = AT_STAGE
            s = 0
        elif mode == MODE_DT:
            at = AT_STEP
        primitives_on(par.nthr, y, phase, eos, par.eta, rho, u, p, c, h)
        while True:
            if at == AT_STEP:
                if mode == MODE_ADVANCE and not (t < ctl.t_stop[0]
                                                 and t < ctl.t_end[0] * (1.0 - 1e-12)
                                                 and nstep + 1 < cap and nstep < last_step):
                    break
                # the acoustic CFL time step, then each effect's limit
                if SHIFTING:
                    dt, hmin = acoustic_time_step(h, c, u, ws.v0s, par.cfl, n_own)
                else:
                    dt, hmin = acoustic_time_step(h, c, u, u, par.cfl, n_own)
                if GRAVITY:
                    dt = time_step_limit(dt, hmin, par.grav)
                if SPRING:
                    dt = spring_time_step(dt, par.spring, par.walls, y[:d], rho, c, h, n_own)
                if STRUCT:
                    dt = structure_time_step(dt, par.structure)
                if PANEL:
                    dt = panel_time_step(dt, par.panel, par.walls, y[:d], rho, c, h, n_own)
                if mode == MODE_DT:
                    ctl.dt[0] = dt
                    return DONE, nl
                at = AT_DT
                if sync:
                    need = NEED_DT          # the all-rank minimum
                    break
            if at == AT_DT:
                if dt < ctl.dt_min[0]:
                    status = DT_COLLAPSE
                    break
                if t + dt > ctl.t_end[0]:
                    dt = ctl.t_end[0] - t
                s = 0
                at = AT_STAGE
            if at == AT_FORCE:
                # [spring_wall, structure, wall_panel] resumed with the all-rank
                # forces of stage s
                if SPRING:
                    ysf = par.spring.y if s == 0 else par.spring.ystage
                    spring_derivative(par.spring, par.walls, ysf, par.spring.ks[s])
                if STRUCT:
                    ysf = par.structure.y if s == 0 else par.structure.ystage
                    structure_derivative(par.structure, ysf, par.structure.ks[s])
                if PANEL:
                    ysf = par.panel.y if s == 0 else par.panel.ystage
                    panel_derivative(par.panel, ysf, par.panel.ks[s])
                s += 1
                at = AT_STAGE if s < nstage else AT_UPDATE
            while at == AT_STAGE or at == AT_STAGE_READY:
                if at == AT_STAGE:
                    if s > 0:
                        stage_state(y, ks, par.rk_a, s, dt, ystage)
                    at = AT_STAGE_READY
                    if sync and mode == MODE_ADVANCE and (s > 0 or SHIFTING):
                        need = NEED_HALO    # halo rows of the stage state; U_k
                        break
                ys = y if s == 0 else ystage
                out = dy if mode == MODE_RHS else ks[s]
                if s > 0:
                    primitives_on(par.nthr, ys, phase, eos, par.eta, rho, u, p, c, h)
                # ---------------- one stage: out = L(ys) ----------------
                x, omega, m, _ = particle_fields(ys, d)
                v0 = u  # Lagrangian transport velocity ([shifting] adds du below)
                walls = par.walls
                drift = 0.0
                if WALL_MOTION:
                    # the wall table at the stage time t + c_s dt (c_s = sum_l a_sl)
                    tau = t
                    if mode == MODE_ADVANCE:
                        for q in range(s):
                            tau += par.rk_a[s, q] * dt
                    drift = walls_at(par.motion, par.walls, tau)
                    walls = par.motion.walls_now
                if SPRING:
                    # the wall table at the wall's stage state
                    ysw = par.spring.y
                    if s > 0:
                        stage_state(par.spring.y, par.spring.ks, par.rk_a, s, dt,
                                    par.spring.ystage)
                        ysw = par.spring.ystage
                    drift = walls_with_spring(par.spring, par.walls, ysw)
                    walls = par.spring.walls_now
                if STRUCT:
                    # the structure's stage state and its boundary particles there
                    yst = par.structure.y
                    if s > 0:
                        stage_state(par.structure.y, par.structure.ks, par.rk_a, s, dt,
                                    par.structure.ystage)
                        yst = par.structure.ystage
                    drift = max(drift, place_particles(par.structure, yst))
                if PANEL:
                    # the panel's stage state (its ghosts carry its velocity)
                    ysp = par.panel.y
                    if s > 0:
                        stage_state(par.panel.y, par.panel.ks, par.rk_a, s, dt, par.panel.ystage)
                        ysp = par.panel.ystage
                valid, hmin, hmax = verlet_check(x, h, nl, drift)
                if not valid:
                    if s == 0 and mode == MODE_ADVANCE and not sync and x.shape[1] > 1:
                        # cell order: re-sort the particles of the step's start state
                        # (one process only: under MPI the decomposition orders the
                        # owned rows) so that the new list pairs nearby rows; the
                        # views x, omega, m see the sorted rows
                        reorder_particles(cell_order(x, SUPPORT * hmax), y, phase, ws.order,
                                          ystage)
                        primitives_on(par.nthr, y, phase, eos, par.eta, rho, u, p, c, h)
                    # ghosts of every particle that can come within 2 h_max of
                    # a wall before the list expires (the bound of the pairs,
                    # engine/neighbours.py), and the candidate pairs within the skin
                    skin = VERLET_SKIN * hmin
                    gsrc, gw = ghost_list(x, SUPPORT * hmax + skin, walls)
                    xg = ghost_positions(x, walls, gsrc, gw)
                    if WALL_MOTION:
                        par.motion.walls_build[:] = walls
                    if SPRING:
                        par.spring.walls_build[:] = walls
                    ncand = nl.cand.shape[1]
                    ntb = thread_count(0, ncand, par.nthr, par.nthr)
                    if ntb == 1:
                        nl = build_neighbour_list(x, h, phase, gsrc, gw, xg, skin,
                                                  ncand + ncand // 4, nl.builds[0] + 1)
                    else:
                        nl = build_neighbour_list_threaded(ntb, x, h, phase, gsrc, gw, xg, skin,
                                                           ncand + ncand // 4, nl.builds[0] + 1)
                    if STRUCT:      # the fluid particles each boundary particle may meet
                        list_pairs(par.structure, x, x.shape[1], SUPPORT * hmax + skin)
                cij = nl.cand
                cb = nl.bounds
                pi, pj, rr, ff, ee, av = nl.pi, nl.pj, nl.r, nl.f, nl.e, nl.a
                # stage pair ranges: same phase [0, k_s), wall ghosts of the same
                # phase [k_s, k_ws) and of the other phase [k_ws, k_w), two phases [k_w, k_m)
                ntg = thread_count(cb[C_SAME], cb[C_SAME + 1], ws.tbuf.shape[0], par.nthr)
                if ntg == 1:
                    k_s = fluid_pair_geometry(cij, cb[C_SAME], cb[C_SAME + 1], x, h, pi, pj, rr,
                                              ee, ff, k0, dtag)
                else:
                    k_s = geometry_threaded(ntg, cij, cb[C_SAME], cb[C_SAME + 1], x, h, pi, pj,
                                            rr, ee, ff, k0, dtag)
                k_ws = k_s
                k_w = k_s
                if WALLS:
                    update_ghosts(x, v0, u, omega, rho, p, c, h, phase, eos, walls, par.gvec,
                                  nl, SUPPORT * hmax)
                    if PANEL:
                        panel_ghosts(par.panel, ysp, nl, x, walls)
                    k_ws = wall_pair_geometry(cij, cb[C_WALL_SAME], cb[C_WALL_SAME + 1], x, h,
                                              nl.g_x, nl.g_h, nl.g_active, pi, pj, rr, ee, ff,
                                              k_s, dtag)
                    k_w = wall_pair_geometry(cij, cb[C_WALL_OTHER], cb[C_WALL_OTHER + 1], x, h,
                                             nl.g_x, nl.g_h, nl.g_active, pi, pj, rr, ee, ff,
                                             k_ws, dtag)
                k_m = fluid_pair_geometry(cij, cb[C_MIXED], cb[C_MIXED + 1], x, h, pi, pj, rr,
                                          ee, ff, k_w, dtag)
                npairs = k_m
                if s == 0:
                    # the kernel-sum filling ratio of the step's start state
                    ntk = thread_count(k0, k_s, ws.tbuf.shape[0], par.nthr)
                    if ntk == 1:
                        cmin, nvoid, cbulk = kernel_sums(k_s, k_w, k_m, pi, pj, rr, ff, h, omega,
                                                         nl.g_h, nl.g_omega, ws.fill, ws.divr,
                                                         ws.near, n_own, dtag)
                    else:
                        cmin, nvoid, cbulk = kernel_sums_threaded(
                            ntk, ws.tbuf, k_s, k_w, k_m, pi, pj, rr, ff, h, omega, nl.g_h,
                            nl.g_omega, ws.fill, ws.divr, ws.near, n_own, dtag)
                    ws.fillmin[0] = cmin
                    ws.fillbulk[0] = cbulk
                    ws.void_count[0] = nvoid
                    if mode == MODE_ADVANCE:
                        buf[rows.fill, nstep] = cmin
                        buf[rows.void, nstep] = nvoid
                        buf[rows.fill_bulk, nstep] = cbulk
                if SHIFTING:
                    local = par.keys[KLOCALSPEED] > 0.5     # U_i instead of U_k
                    if not sync and not local:
                        phase_speed_max(u, phase, ws.umax)   # U_k (the driver's under MPI)
                    # the same-phase gradient sum on one or nsh threads, then the rest;
                    # none without a Fickian shift (par.shift = 0: the standoff alone, v0 = u)
                    ws.sgrad.fill(0.0)
                    nsh = thread_count(k0, k_s, ws.tbuf.shape[0], par.nthr)
                    if par.shift > 0.0 and nsh == 1:
                        shifting_gradient_same(k0, k_s, pi, pj, rr, ee, ff, h, omega, ws.sgrad,
                                               dtag)
                    elif par.shift > 0.0:
                        shifting_threaded(nsh, ws.tbuf, k0, k_s, pi, pj, rr, ee, ff, h, omega,
                                          dtag)
                        reduce_rows(ws.tbuf, nsh, k0, ws.sgrad)
                    shifting_finish(k_s, k_ws, k_w, k_m, pi, pj, rr, ee, ff, h, omega, nl.g_h,
                                    nl.g_omega, u, phase, ws.umax, par.shift, ws.sgrad, ws.sflag,
                                    ws.v0s, ws.divr, par.keys[KSURFACE] > 0.5, local,
                                    ws.sspeed, dtag)
                    v0 = ws.v0s
                    if WALLS and par.keys[KSTANDOFF] > 0.0:
                        # numerics.wall_standoff: v0 keeps particles off the walls
                        wall_standoff(x, omega, walls, par.keys[KSTANDOFF], v0)
                    if WALLS:   # the ghosts' transport velocity mirrors the shifted one
                        update_ghosts(x, v0, u, omega, rho, p, c, h, phase, eos, walls,
                                      par.gvec, nl, SUPPORT * hmax)
                        if PANEL:
                            panel_ghosts(par.panel, ysp, nl, x, walls)
                if MUSCL:
                    bsame, grad = ws.bsame, ws.grad
                    bsame.fill(0.0)
                    grad.fill(0.0)
                    # threaded over chunks of the same-phase pairs (engine/threads.py)
                    ntm = thread_count(k0, k_s, ws.tbm.shape[0], par.nthr)
                    if ntm == 1:
                        same_phase_sums_fluid(k0, k_s, pi, pj, rr, ee, ff, omega, p, u, bsame,
                                              grad, dtag)
                    else:
                        sums_threaded(ntm, ws.tbm, ws.tbg, k0, k_s, pi, pj, rr, ee, ff, omega,
                                      p, u, dtag)
                        reduce_particles(ws.tbm, ntm, bsame)
                        reduce_particles(ws.tbg, ntm, grad)
                    if WALLS:
                        same_phase_sums_wall(k_s, k_ws, pi, pj, rr, ee, ff, p, u, nl.g_omega,
                                             nl.g_p, nl.g_u, bsame, grad, dtag)
                if RENORM:
                    ball = ws.ball
                    if MUSCL:
                        ball[:] = ws.bsame
                    else:
                        ball.fill(0.0)
                        moments_fluid(k0, k_s, pi, pj, rr, ee, ff, omega, ball, dtag)
                        if WALLS:
                            moments_wall(k_s, k_ws, pi, pj, rr, ee, ff, nl.g_omega, ball, dtag)
                    if WALLS:
                        moments_wall(k_ws, k_w, pi, pj, rr, ee, ff, nl.g_omega, ball, dtag)
                    moments_fluid(k_w, k_m, pi, pj, rr, ee, ff, omega, ball, dtag)
                    invert_moments(ball, dtag)
                    ntv = thread_count(k0, k_s, ws.tbuf.shape[0], par.nthr)
                    if ntv == 1:
                        pair_vectors_fluid(k0, k_s, pi, pj, ee, ff, ball, av, dtag)
                    else:
                        pair_vectors_threaded(ntv, k0, k_s, pi, pj, ee, ff, ball, av, dtag)
                    if WALLS:
                        pair_vectors_wall(k_s, k_w, pi, pj, ee, ff, ball, nl.g_src, av, dtag)
                    pair_vectors_fluid(k_w, k_m, pi, pj, ee, ff, ball, av, dtag)
                else:
                    pair_vectors_plain_range(k0, k_m, ee, ff, av, dtag)
                if MUSCL:
                    invert_moments(ws.bsame, dtag)
                    apply_correction(ws.bsame, ws.grad, dtag)
                start_derivative(v0, out)
                _, domega, dm, dq = particle_fields(out, d)
                # the same-phase loop of this effect set (fluxes.same_phase), on one
                # thread or on nts threads over chunks of the pairs (engine/threads.py)
                nts = thread_count(k0, k_s, ws.tbuf.shape[0], par.nthr)
                if nts == 1:
                    F.same_phase(SAME, k0, k_s, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                 phase, eos, ws.grad, par.gvec, dm, domega, dq, dtag)
                else:
                    same_phase_threaded(SAME, nts, ws.tbuf, k0, k_s, pi, pj, rr, ee, av, omega,
                                        rho, u, p, c, v0, phase, eos, ws.grad, par.gvec, dtag)
                    reduce_rows(ws.tbuf, nts, d, out)
                if INTERFACE:
                    if GRAVITY and RIEMANN == ACOUSTIC:
                        F.iface_ac_g(k_w, k_m, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                     phase, omega, rho, u, p, c, v0, phase, eos, par.gvec,
                                     domega, dq, nl.g_walls, -1, n_own, par.spring.force,
                                     ws.grad, nl.g_src, walls, dtag)
                    elif GRAVITY:
                        F.iface_ex_g(k_w, k_m, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                     phase, omega, rho, u, p, c, v0, phase, eos, par.gvec,
                                     domega, dq, nl.g_walls, -1, n_own, par.spring.force,
                                     ws.grad, nl.g_src, walls, dtag)
                    elif RIEMANN == ACOUSTIC:
                        F.iface_ac(k_w, k_m, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                   phase, omega, rho, u, p, c, v0, phase, eos, par.gvec,
                                   domega, dq, nl.g_walls, -1, n_own, par.spring.force,
                                   ws.grad, nl.g_src, walls, dtag)
                    else:
                        F.iface_ex(k_w, k_m, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                   phase, omega, rho, u, p, c, v0, phase, eos, par.gvec,
                                   domega, dq, nl.g_walls, -1, n_own, par.spring.force,
                                   ws.grad, nl.g_src, walls, dtag)
                if WALLS and SPRING:
                    # [spring_wall] the wall loop also sums the fluid's force on the wall
                    fsum = par.spring.force
                    fsum.fill(0.0)
                    if GRAVITY:
                        F.wall_ac_g_f(k_s, k_w, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                      phase, nl.g_omega, nl.g_rho, nl.g_u, nl.g_p, nl.g_c,
                                      nl.g_v0, nl.g_phase, eos, par.gvec, domega, dq, nl.g_walls,
                                      par.spring.row[0], n_own, fsum,
                                      ws.grad, nl.g_src, walls, dtag)
                    else:
                        F.wall_ac_f(k_s, k_w, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                    phase, nl.g_omega, nl.g_rho, nl.g_u, nl.g_p, nl.g_c,
                                    nl.g_v0, nl.g_phase, eos, par.gvec, domega, dq, nl.g_walls,
                                    par.spring.row[0], n_own, fsum, ws.grad, nl.g_src, walls, dtag)
                elif WALLS and PANEL:
                    # [wall_panel] the wall loop also sums the fluid's force per ghost
                    fg = np.zeros((d, nl.g_src.shape[0]))
                    if WALL_MUSCL:
                        F.panel_muscl(WMV, k_s, k_w, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                      phase, nl.g_omega, nl.g_rho, nl.g_u, nl.g_p, nl.g_c,
                                      nl.g_v0, nl.g_phase, eos, par.gvec, domega, dq,
                                      nl.g_walls, -1, n_own, fg, ws.grad, nl.g_src, walls, dtag)
                    elif GRAVITY:
                        F.wall_ac_g_fg(k_s, k_w, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                       phase, nl.g_omega, nl.g_rho, nl.g_u, nl.g_p, nl.g_c,
                                       nl.g_v0, nl.g_phase, eos, par.gvec, domega, dq,
                                       nl.g_walls, -1, n_own, fg, ws.grad, nl.g_src, walls, dtag)
                    else:
                        F.wall_ac_fg(k_s, k_w, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                     phase, nl.g_omega, nl.g_rho, nl.g_u, nl.g_p, nl.g_c,
                                     nl.g_v0, nl.g_phase, eos, par.gvec, domega, dq, nl.g_walls,
                                     -1, n_own, fg, ws.grad, nl.g_src, walls, dtag)
                    panel_loads(par.panel, ysp, nl, x, walls, fg)
                elif WALLS and WALL_MUSCL:
                    # [wall_muscl] MUSCL states on the same-phase ghost pairs (frow -1: no
                    # force summed)
                    F.wall_muscl(WMV, k_s, k_w, pi, pj, rr, ee, av, omega, rho, u, p, c, v0, phase,
                                 nl.g_omega, nl.g_rho, nl.g_u, nl.g_p, nl.g_c, nl.g_v0,
                                 nl.g_phase, eos, par.gvec, domega, dq, nl.g_walls, -1, n_own,
                                 par.spring.force, ws.grad, nl.g_src, walls, dtag)
                elif WALLS:
                    if GRAVITY:
                        F.wall_ac_g(k_s, k_w, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                    phase, nl.g_omega, nl.g_rho, nl.g_u, nl.g_p, nl.g_c,
                                    nl.g_v0, nl.g_phase, eos, par.gvec, domega, dq, nl.g_walls,
                                    -1, n_own, par.spring.force, ws.grad, nl.g_src, walls, dtag)
                    else:
                        F.wall_ac(k_s, k_w, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                                  phase, nl.g_omega, nl.g_rho, nl.g_u, nl.g_p, nl.g_c,
                                  nl.g_v0, nl.g_phase, eos, par.gvec, domega, dq, nl.g_walls,
                                  -1, n_own, par.spring.force, ws.grad, nl.g_src, walls, dtag)
                if STRUCT:
                    # [structure] the boundary-particle pairs of the owned particles
                    npairs += structure_pairs(par.structure, x, omega, rho, u, p, c, h, v0,
                                              phase, eos, par.gvec, domega, dq, GRAVITY, n_own)
                if GRAVITY:
                    body_force(m, par.gvec, dq)
                if (SPRING or STRUCT or PANEL) and sync and mode == MODE_ADVANCE:
                    at = AT_FORCE           # the all-rank force on the wall / structure first
                    need = NEED_FORCE
                    break
                if SPRING:
                    spring_derivative(par.spring, par.walls, ysw, par.spring.ks[s])
                if STRUCT:
                    structure_derivative(par.structure, yst, par.structure.ks[s])
                if PANEL:
                    panel_derivative(par.panel, ysp, par.panel.ks[s])
                # ---------------- end of the stage ----------------
                s += 1
                at = AT_STAGE if s < nstage else AT_UPDATE
            if need != DONE or mode == MODE_RHS:
                break
            if at == AT_UPDATE:
                rk_update(y, ks, par.rk_b, dt)
                if SPRING:
                    rk_update(par.spring.y, par.spring.ks, par.rk_b, dt)
                if STRUCT:
                    rk_update(par.structure.y, par.structure.ks, par.rk_b, dt)
                if PANEL:
                    rk_update(par.panel.y, par.panel.ks, par.rk_b, dt)
                t += dt
                nstep += 1
                if WALLS and par.keys[KREFLECT] > 0.5:
                    # numerics.wall_reflection: the safeguard against particles
                    # carried through a wall (physics/walls.py reflect_at_walls)
                    walls = par.walls
                    if WALL_MOTION:
                        walls_at(par.motion, par.walls, t)
                        walls = par.motion.walls_now
                    if SPRING:
                        walls_with_spring(par.spring, par.walls, par.spring.y)
                        walls = par.spring.walls_now
                    xe, _, me, qe = particle_fields(y, d)
                    ws.reflections[0] += reflect_at_walls(xe, me, qe, n_own, walls)
                at = AT_RECORD
                if sync:
                    need = NEED_STATE       # halo rows of the new state
                    break
            if at == AT_RECORD:
                primitives_on(par.nthr, y, phase, eos, par.eta, rho, u, p, c, h)
                pts = par.probe_pts
                if WALL_MOTION:         # probes on a moving wall move with it
                    probes_at(par.motion, par.probe_pts, par.walls, t)
                    pts = par.motion.probes_now
                if SPRING:              # probes on the spring wall move with it
                    walls_with_spring(par.spring, par.walls, par.spring.y)
                    probes_with_spring(par.spring, par.probe_pts, par.walls)
                    pts = par.spring.probes_now
                status, bad = record(y, n_own, phase, eos, rho, p, h, par.grav, pts,
                                     par.iprobe, par.lo, par.hi, ws.col, ws.pden)
                if WALLS:
                    ws.col[par.effect_rows[WL] - rows.probe] = ws.reflections[0]
                    ws.reflections[0] = 0.0
                if WALL_MOTION:
                    record_motion(par.motion, t, ws.col, par.effect_rows[WM] - rows.probe)
                if SPRING:
                    record_spring(par.spring, ws.col, par.effect_rows[SW] - rows.probe)
                if STRUCT:
                    record_structure(par.structure, ws.col, par.effect_rows[ST] - rows.probe)
                    if status == 0 and par.structure.status[0] != 0:
                        status = PAIRS_FULL
                if PANEL:
                    record_panel(par.panel, ws.col, par.effect_rows[WP] - rows.probe)
                at = AT_STEP
                if sync:
                    need = NEED_RECORD      # the all-rank probes, diagnostics and health
                    break
                buf[rows.t, nstep] = t
                buf[rows.dt, nstep] = dt
                for r in range(ws.col.shape[0]):
                    buf[rows.probe + r, nstep] = ws.col[r]
                buf[rows.fill, nstep] = np.nan   # filled at the next step's first stage
                buf[rows.void, nstep] = np.nan
                buf[rows.fill_bulk, nstep] = np.nan
                if status != 0:
                    break
        ctl.pairs[0] = npairs
        if mode == MODE_ADVANCE:        # (an evaluation leaves the step where it was)
            ctl.t[0] = t
            ctl.dt[0] = dt
            ctl.step[0] = nstep
            ctl.stage[0] = s
            ctl.at[0] = at
            ctl.status[0] = status
            ctl.bad[0] = bad
        return need, nl

    return variant(kernel, switches_tag(sw))
