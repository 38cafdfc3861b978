"""Benchmark: the default job (Table 1 case R1, 1D gas column, dx = 0.125 m, 1.5 s).

Prints, with the JIT compile time apart from the run:
  * cold compile: a fresh process with an empty numba cache (NUMBA_CACHE_DIR
    pointed at a temporary directory): import + first compile of every kernel
    the scene uses;
  * warm run: wall time of R1 to t = 1.5 s (target < 5 s), steps,
    particle-steps/s, pair evaluations/s over the whole step (all passes),
    peak resident memory;
  * cost of each effect: time per step with the effect on and off.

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
from sphimpact.scene import load_scene
from sphimpact.engine import simulate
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
    from sphimpact.integrator import INTEGRATORS
    return len(INTEGRATORS[scene.get("numerics.integrator")].b)


def timed_run(overrides):
    from sphimpact.engine import simulate
    from sphimpact.scene import load_scene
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
    print("\ncost of each effect (R1 to t = 0.3 s; time per step):")
    base = ["numerics.t_end=0.3"]
    r0, _ = timed_run(base)
    t_on = r0.wall_time_s / r0.n_steps
    print(f"  {'all implied effects':<28} {t_on * 1e6:8.1f} us/step  ({', '.join(r0.effects)})")
    for effect in ("muscl", "renormalization", "gravity"):
        r1, _ = timed_run(base + [f"effects.disable=[\"{effect}\"]"])
        t_off = r1.wall_time_s / r1.n_steps
        print(f"  {'without ' + effect:<28} {t_off * 1e6:8.1f} us/step  "
              f"(the effect costs {100 * (t_on - t_off) / t_on:+.0f} % of a step)")
    # walls and interface: the shock tube (no gravity), with and without walls
    from sphimpact.engine import simulate
    from sphimpact.scene import load_scene
    for label, extra in (("shock tube, walls", []), ("shock tube, no walls", ["geometry.walls=false"])):
        ov = ["numerics.dx=0.002"] + extra
        simulate(load_scene("shock_tube_1d", ov + ["numerics.t_end=1e-6"]))
        rr = simulate(load_scene("shock_tube_1d", ov))
        print(f"  {label:<28} {rr.wall_time_s / rr.n_steps * 1e6:8.1f} us/step  "
              f"({rr.n_particles} particles; {', '.join(rr.effects)})")


if __name__ == "__main__":
    main()
