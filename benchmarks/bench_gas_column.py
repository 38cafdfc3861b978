"""Benchmark: the default job (Table 1 case R1, 1D gas column, dx = 0.125 m, 1.5 s).

Prints, with the JIT compile time apart from the run:
  * cold compile: a fresh process with an empty numba cache (NUMBA_CACHE_DIR
    pointed at a temporary directory): import + first compile of every kernel
    the scene uses;
  * warm run: wall time of R1 to t = 1.5 s (target < 5 s), steps,
    particle-steps/s, pair evaluations/s over the whole step (all passes),
    peak resident memory;
  * cost of each effect: time per step with the effect on and off (and a
    spring-mounted bottom wall, 100 kg/m^2 on 1e6 Pa/m, against the fixed one).

    python benchmarks/bench_gas_column.py [--skip-cold]
"""
import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

COLD = r"""
import time
t0 = time.perf_counter()
from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
t1 = time.perf_counter()
r = simulate(load_scene("gas_column_1d", ["numerics.t_end=0.01"]))
print(f"{t1 - t0:.3f} {r.compile_time_s:.3f}")
"""


def cold_compile():
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-c", COLD], env=env, capture_output=True,
                             text=True, check=True).stdout.split()
        total = time.perf_counter() - t0
    return float(out[0]), float(out[1]), total


def stages_per_step(scene):
    from sphimpact.engine.integrator import INTEGRATORS
    return len(INTEGRATORS[scene.get("numerics.integrator")].b)


def timed_run(overrides):
    from sphimpact.engine.driver import simulate
    from sphimpact.config.scene import load_scene
    scene = load_scene("gas_column_1d", overrides)
    simulate(load_scene("gas_column_1d", overrides + ["numerics.t_end=0.001"]))  # warm
    r = simulate(scene)
    pairs = r.extra_attrs.get("n_pairs", 0) * stages_per_step(scene) * r.n_steps
    return r, pairs


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-cold", action="store_true")
    args = ap.parse_args()
    if not args.skip_cold:
        imp, comp, total = cold_compile()
        print(f"cold start (empty numba cache): import {imp:.2f} s, JIT compile {comp:.2f} s "
              f"(target < 30 s), process total {total:.2f} s")
    r, pairs = timed_run([])
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"R1 warm: {r.wall_time_s:.2f} s wall to t = 1.5 s (target < 5 s), compile/cache load "
          f"{r.compile_time_s:.3f} s, {r.n_steps} steps, {r.n_particles} particles, "
          f"{r.n_steps * r.n_particles / r.wall_time_s:.3g} particle-steps/s, "
          f"{pairs / r.wall_time_s:.3g} pairs/s (whole step), {r.wall_time_s / r.n_steps * 1e6:.1f} "
          f"us/step, peak RSS {rss:.0f} MiB")
    print("\ncost of each effect: one right-hand-side evaluation on the same state "
          "(R1 initial state; shock tube for walls), best of 5 x 200:")
    from sphimpact.engine.assembly import Engine
    from sphimpact.config.scene import load_scene
    
    def rhs_time(kind, overrides):
        scene = load_scene(kind, overrides)
        setup = scene.case.build(scene)
        engine = Engine(scene, setup)
        y = setup.y.copy()
        engine.rhs(y)
        best = 1e9
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(200):
                engine.rhs(y)
            best = min(best, (time.perf_counter() - t0) / 200)
        return best, engine.effects

    t_all, eff = rhs_time("gas_column_1d", [])
    print(f"  {'R1, all implied effects':<30} {t_all * 1e6:8.1f} us/RHS  ({', '.join(eff)})")
    for effect in ("muscl", "renormalization", "gravity"):
        t_off, _ = rhs_time("gas_column_1d", [f"effects.disable=[\"{effect}\"]"])
        print(f"  {'R1 without ' + effect:<30} {t_off * 1e6:8.1f} us/RHS  "
              f"(the effect costs {100 * (t_all - t_off) / t_all:+.0f} % of an evaluation)")
    spring = ["wall.name=bottom", "wall.mass=100", "wall.stiffness=1e6"]
    t_sp, _ = rhs_time("gas_column_1d", spring)
    print(f"  {'R1 on a spring-mounted wall':<30} {t_sp * 1e6:8.1f} us/RHS  "
          f"(spring_wall costs {100 * (t_sp - t_all) / t_all:+.0f} % of an evaluation)")
    r_sp, _ = timed_run(spring)
    print(f"  R1 on a spring-mounted wall, whole run: {r_sp.wall_time_s:.2f} s wall to t = 1.5 s, "
          f"{r_sp.n_steps} steps (fixed wall: {r.wall_time_s:.2f} s, {r.n_steps} steps)")
    ov = ["numerics.dx=0.002"]
    t_w, eff = rhs_time("shock_tube_1d", ov)
    t_nw, _ = rhs_time("shock_tube_1d", ov + ["geometry.walls=false"])
    print(f"  {'shock tube (500), walls':<30} {t_w * 1e6:8.1f} us/RHS  ({', '.join(eff)})")
    print(f"  {'shock tube (500), no walls':<30} {t_nw * 1e6:8.1f} us/RHS  "
          f"(walls cost {100 * (t_w - t_nw) / t_w:+.0f} %)")
    print("  (an evaluation includes the stage overhead; the single-RHS entry point "
          "also re-checks the neighbour list)")


if __name__ == "__main__":
    main()
