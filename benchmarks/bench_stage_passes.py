"""Benchmark: where one right-hand-side evaluation of the 2D falling patch
(Table 2, R1) spends its time, pass by pass, on one thread.

The scene's engine is stepped a few steps from its lattice (so the Verlet
list, the ghosts and the MUSCL gradients are those of a running case), then
every pass of one stage (engine/stepper.py, steps 1-6 of its docstring) is
called on its own from Python, in the stepper's order and with the
stepper's arguments, best of ``--repeat`` calls each (the compiled passes are
loaded or compiled by a first call, apart). Prints per pass: ms per call,
its share of the sum, and the pairs (or particles) it visits per second;
which passes run on threads when there are several (engine/threads.py; the
others are serial at any thread count); then the whole stage through the
stepper (MODE_RHS) for comparison, and the full scheme's particle-RHS/s per
core.

    python benchmarks/bench_stage_passes.py [--dx 0.1] [--steps 20] [--repeat 20]
"""
import argparse
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from sphimpact.config.scene import load_scene  # noqa: E402
from sphimpact.engine.assembly import Engine  # noqa: E402
from sphimpact.engine.neighbours import (C_MIXED, C_SAME, C_WALL_OTHER, C_WALL_SAME,  # noqa: E402
                                         fluid_pair_geometry, verlet_check,
                                         wall_pair_geometry)
from sphimpact.engine.rk import acoustic_time_step, stage_state  # noqa: E402
from sphimpact.engine.state import particle_fields, primitives, start_derivative  # noqa: E402
from sphimpact.physics import fluxes as F  # noqa: E402
from sphimpact.physics.gravity import body_force  # noqa: E402
from sphimpact.physics.kernels import SUPPORT  # noqa: E402
from sphimpact.physics.muscl import (apply_correction, same_phase_sums_fluid,  # noqa: E402
                                     same_phase_sums_wall)
from sphimpact.physics.renormalisation import (invert_moments, moments_fluid,  # noqa: E402
                                               moments_wall, pair_vectors_fluid,
                                               pair_vectors_wall)
from sphimpact.physics.shifting import (kernel_sums, phase_speed_max,  # noqa: E402
                                        shifting_finish, shifting_gradient_same)
from sphimpact.physics.walls import update_ghosts  # noqa: E402


def best(fn, repeat):
    fn()                                    # load / compile, apart
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", type=float, default=0.1)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=20)
    a = ap.parse_args()

    scene = load_scene("falling_patch_2d", [f"numerics.dx={a.dx}", "numerics.t_end=10"])
    setup = scene.case.build(scene)
    eng = Engine(scene, setup)
    y = setup.y.copy()
    buf = np.empty((eng.rows.n, a.steps + 8))
    eng.warm_up(y, buf)
    eng.advance(y, 10.0, 1e-6 * eng.dt(y), buf, budget=a.steps)
    par, ws, nl, phase, eos = eng.params, eng.ws, eng.nl, eng.phase, eng.params.eos
    sw = eng.switches
    assert sw.walls and sw.interface and sw.muscl and sw.renormalization and sw.shifting \
        and sw.gravity, sw
    d = setup.dim
    dtag = par.dtag
    rho, u, p, c, h = ws.rho, ws.u, ws.p, ws.c, ws.h
    k0 = np.int64(0)
    walls = par.walls
    x, omega, m, _ = particle_fields(y, d)
    out = np.zeros_like(y)
    cb = nl.bounds
    cij = nl.cand
    pi, pj, rr, ff, ee, av = nl.pi, nl.pj, nl.r, nl.f, nl.e, nl.a
    n = y.shape[1]
    hmax = float(h.max())
    ks = {}

    def geometry():
        ks["s"] = fluid_pair_geometry(cij, cb[C_SAME], cb[C_SAME + 1], x, h, pi, pj, rr, ee, ff,
                                      k0, dtag)
        ks["ws"] = wall_pair_geometry(cij, cb[C_WALL_SAME], cb[C_WALL_SAME + 1], x, h, nl.g_x,
                                      nl.g_h, nl.g_active, pi, pj, rr, ee, ff, ks["s"], dtag)
        ks["w"] = wall_pair_geometry(cij, cb[C_WALL_OTHER], cb[C_WALL_OTHER + 1], x, h, nl.g_x,
                                     nl.g_h, nl.g_active, pi, pj, rr, ee, ff, ks["ws"], dtag)
        ks["m"] = fluid_pair_geometry(cij, cb[C_MIXED], cb[C_MIXED + 1], x, h, pi, pj, rr, ee,
                                      ff, ks["w"], dtag)
    geometry()
    k_s, k_ws, k_w, k_m = ks["s"], ks["ws"], ks["w"], ks["m"]
    v0 = ws.v0s
    passes = []

    def add(name, fn, count, threaded=False):
        passes.append((name, best(fn, a.repeat), count, threaded))

    add("primitives", lambda: primitives(y, phase, eos, par.eta, rho, u, p, c, h), n)
    add("time step", lambda: acoustic_time_step(h, c, u, ws.v0s, par.cfl, n), n)
    add("stage state", lambda: stage_state(y, ws.ks, par.rk_a, 1, 1e-9, ws.ystage), n)
    add("verlet check", lambda: verlet_check(x, h, nl, 0.0), n)
    add("pair geometry", geometry, cb[C_MIXED + 1] - cb[C_SAME], True)
    add("ghost update", lambda: update_ghosts(x, u, u, omega, rho, p, c, h, phase, eos, walls,
                                              par.gvec, nl, SUPPORT * hmax), nl.g_src.shape[0])
    add("kernel sums (step start)",
        lambda: kernel_sums(k_s, k_w, k_m, pi, pj, rr, ff, h, omega, nl.g_h, nl.g_omega,
                            ws.fill, ws.divr, ws.near, n, dtag), k_m)

    def shift_gradient():
        ws.sgrad.fill(0.0)
        shifting_gradient_same(k0, k_s, pi, pj, rr, ee, ff, h, omega, ws.sgrad, dtag)
    add("shifting gradient", shift_gradient, k_s, True)
    add("shifting finish", lambda: (phase_speed_max(u, phase, ws.umax), shifting_finish(
        k_s, k_ws, k_w, k_m, pi, pj, rr, ee, ff, h, omega, nl.g_h, nl.g_omega, u, phase,
        ws.umax, par.shift, ws.sgrad, ws.sflag, ws.v0s, ws.divr, False, False, ws.sspeed,
        dtag)), n)
    add("ghost update (shifted v0)",
        lambda: update_ghosts(x, v0, u, omega, rho, p, c, h, phase, eos, walls, par.gvec, nl,
                              SUPPORT * hmax), nl.g_src.shape[0])

    def muscl_sums():
        ws.bsame.fill(0.0)
        ws.grad.fill(0.0)
        same_phase_sums_fluid(k0, k_s, pi, pj, rr, ee, ff, omega, p, u, ws.bsame, ws.grad, dtag)
    add("MUSCL sums", muscl_sums, k_s, True)
    add("MUSCL wall sums", lambda: same_phase_sums_wall(
        k_s, k_ws, pi, pj, rr, ee, ff, p, u, nl.g_omega, nl.g_p, nl.g_u, ws.bsame, ws.grad,
        dtag), k_ws - k_s)
    bsame0 = ws.bsame.copy()
    grad0 = ws.grad.copy()

    def moments():
        ws.ball[:] = bsame0
        moments_wall(k_ws, k_w, pi, pj, rr, ee, ff, nl.g_omega, ws.ball, dtag)
        moments_fluid(k_w, k_m, pi, pj, rr, ee, ff, omega, ws.ball, dtag)
        invert_moments(ws.ball, dtag)
    add("renormalisation: B_i", moments, n)
    add("renormalisation: A_ij", lambda: pair_vectors_fluid(k0, k_s, pi, pj, ee, ff, ws.ball,
                                                            av, dtag), k_s, True)
    add("renormalisation: A_ij rest", lambda: (
        pair_vectors_wall(k_s, k_w, pi, pj, ee, ff, ws.ball, nl.g_src, av, dtag),
        pair_vectors_fluid(k_w, k_m, pi, pj, ee, ff, ws.ball, av, dtag)), k_m - k_s)

    def correction():
        ws.bsame[:] = bsame0
        ws.grad[:] = grad0
        invert_moments(ws.bsame, dtag)
        apply_correction(ws.bsame, ws.grad, dtag)
    add("MUSCL correction", correction, n)
    _, domega, dm, dq = particle_fields(out, d)

    def same():
        start_derivative(v0, out)
        F.same_phase(sw.same_variant, k0, k_s, pi, pj, rr, ee, av, omega, rho, u, p, c, v0,
                     phase, eos, ws.grad, par.gvec, dm, domega, dq, dtag)
    add("same-phase fluxes", same, k_s, True)
    for name, var in (("  (first order, same pairs)", 2), ("  (MUSCL minmod)", 4)):
        add(name, lambda var=var: (start_derivative(v0, out), F.same_phase(
            var, k0, k_s, pi, pj, rr, ee, av, omega, rho, u, p, c, v0, phase, eos, ws.grad,
            par.gvec, dm, domega, dq, dtag)), k_s)
    # the same loop without its vector path (fluxes.same_phase_loop: the general path
    # alone, the result bitwise the same); its compile is apart, in best()'s first call
    general = F.same_phase_loop(True, F.VANLEER if int(sw.same_variant) >= 6 else F.MINMOD,
                                int(sw.riemann), False, vector=False)
    add("  (general path alone)", lambda: (start_derivative(v0, out), general(
        k0, k_s, pi, pj, rr, ee, av, omega, rho, u, p, c, v0, phase, eos, ws.grad, par.gvec, dm,
        domega, dq, dtag)), k_s)
    add("interface fluxes",
        lambda: F.iface_ac_g(k_w, k_m, pi, pj, rr, ee, av, omega, rho, u, p, c, v0, phase,
                             omega, rho, u, p, c, v0, phase, eos, par.gvec, domega, dq,
                             nl.g_walls, -1, n, par.spring.force, ws.grad, nl.g_src, walls,
                             dtag), k_m - k_w)
    add("wall fluxes",
        lambda: F.wall_ac_g(k_s, k_w, pi, pj, rr, ee, av, omega, rho, u, p, c, v0, phase,
                            nl.g_omega, nl.g_rho, nl.g_u, nl.g_p, nl.g_c, nl.g_v0, nl.g_phase,
                            eos, par.gvec, domega, dq, nl.g_walls, -1, n, par.spring.force,
                            ws.grad, nl.g_src, walls, dtag), k_w - k_s)
    add("body force", lambda: body_force(m, par.gvec, dq), n)

    total = sum(t for name, t, _, _ in passes if not name.startswith("  ("))
    serial = sum(t for name, t, _, th in passes if not name.startswith("  (") and not th)
    print(f"R1, dx = {a.dx} m: {n} particles, {k_s} same-phase, {k_w - k_s} wall, "
          f"{k_m - k_w} interface pairs, {nl.g_src.shape[0]} ghosts, {len(sw.__class__._fields)}"
          f" switches {tuple(sw)}")
    print(f"{'pass':<28}{'ms/call':>9}{'share':>8}{'M items/s':>11}  on threads")
    for name, t, cnt, th in passes:
        print(f"{name:<28}{t * 1e3:9.3f}{100 * t / total:7.1f}%{cnt / t / 1e6:11.1f}  "
              f"{'yes' if th else ''}")
    print("(lines in parentheses: the same pairs through another variant, for comparison;"
          " not in the sum)")
    print(f"{'sum of the passes':<28}{total * 1e3:9.3f}   of which serial on any thread "
          f"count {serial * 1e3:.3f} ms ({100 * serial / total:.0f} %: the kernel sums at a "
          f"step's first stage only)")
    dy = np.zeros_like(y)
    t_rhs = best(lambda: eng.kernel(1, eng.ctl, y, phase, par, nl, ws, eng._nobuf, dy),
                 a.repeat)
    print(f"{'stepper, one RHS':<28}{t_rhs * 1e3:9.3f}   -> {n / t_rhs / 1e6:.3f} M "
          f"particle-RHS/s per core (kernel sums included: the first stage's)")


if __name__ == "__main__":
    main()
