"""Benchmark: what MUSCL states on the wall pairs (the wall_muscl effect,
docs/METHOD.md §3.2) cost in a whole step: the 2D gas pocket (quarter model,
two symmetry planes and the tank's walls; 2 p0, liquid c0 = 300 m/s, the
liquid's dissipation limiter as in campaigns/gas_pocket.toml) stepped for a
fixed number of RK4 steps from its initial state, with and without the key,
each measurement in its own process on one thread with a warm numba cache (the
cache load or JIT compile reported apart), the two alternated --repeat times,
best kept. Run on an idle machine.

Prints per variant: particles, steps, wall time of the steps, particle-steps/s,
particle-RHS/s, pairs/s (interacting pairs at the last stage x stages x steps / s),
and the wall-time ratio.

    python benchmarks/bench_wall_muscl.py [--dx 0.1] [--steps 60] [--repeat 3]
"""
import argparse
import json
import os
import subprocess
import sys

RUN = r"""
import json, sys, time
import numpy as np
from sphimpact.config.scene import load_scene
from sphimpact.engine.assembly import Engine
from sphimpact.engine.integrator import INTEGRATORS
dx, steps, wm = float(sys.argv[1]), int(sys.argv[2]), sys.argv[3] == "1"
scene = load_scene("gas_pocket_2d", [f"numerics.dx={dx}", "numerics.t_end=10",
                                     "phases.liquid.c0=300",
                                     "phases.liquid.dissipation_limiter=3.0",
                                     f"numerics.wall_muscl={'true' if wm else 'false'}"])
setup = scene.case.build(scene)
eng = Engine(scene, setup)
y = setup.y.copy()
buf = np.empty((eng.rows.n, steps + 8))
t0 = time.perf_counter()
eng.warm_up(y, buf)
t1 = time.perf_counter()
eng.advance(y, 10.0, 1e-6 * eng.dt(y), buf, budget=steps)
t2 = time.perf_counter()
print(json.dumps(dict(load=t1 - t0, wall=t2 - t1, steps=eng.step, n=y.shape[1],
                      pairs=eng.pairs,
                      stages=len(INTEGRATORS[scene.get("numerics.integrator")].b))))
"""


def measure(dx, steps, wm):
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", RUN, str(dx), str(steps), "1" if wm else "0"],
                         env=env, capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", type=float, default=0.1)
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    for wm in (False, True):                       # fill the cache, report the compile
        r = measure(0.25, 1, wm)
        print(f"wall_muscl={wm}: cache load or compile {r['load']:.1f} s", flush=True)
    best = {}
    for _ in range(args.repeat):
        for wm in (False, True):
            r = measure(args.dx, args.steps, wm)
            if wm not in best or r["wall"] < best[wm]["wall"]:
                best[wm] = r
    for wm, r in best.items():
        stages = r["stages"]
        rate = r["steps"] * r["n"] / r["wall"]
        print(f"dx {args.dx} m, wall_muscl={wm}: {r['n']} particles, {r['steps']} steps in "
              f"{r['wall']:.2f} s, {rate:.3g} particle-steps/s, {rate * stages:.3g} "
              f"particle-RHS/s, {r['steps'] * stages * r['pairs'] / r['wall']:.3g} pairs/s")
    print(f"ratio with/without: {best[True]['wall'] / best[False]['wall']:.3f}")


if __name__ == "__main__":
    main()
