"""Benchmark: what MUSCL states on the wall pairs (the wall_muscl effect,
docs/METHOD.md §3.2) cost in a whole step: the 2D gas pocket (quarter model,
two symmetry planes and the tank's walls; 2 p0, liquid c0 = 300 m/s, the
liquid's dissipation limiter as in campaigns/gas_pocket.toml) stepped for a
fixed number of RK4 steps from its initial state, with and without the key,
each measurement in its own process on one thread with a warm numba cache (the
cache load or JIT compile reported apart), the two alternated --repeat times,
best kept. Run on an idle machine.

With ``--scene dam_break``: the liquid-only dam break (H/dx = 40 at the default
dx 0.0075 m) with its wall treatment (MUSCL wall pairs, first order towards a
particle's own mirror when it approaches, the standoff; docs/METHOD.md §3.8)
against first-order wall pairs without the standoff, from the released column.

Prints per variant: particles, steps, wall time of the steps, particle-steps/s,
particle-RHS/s, pairs/s (interacting pairs at the last stage x stages x steps / s),
and the wall-time ratio.

    python benchmarks/bench_wall_muscl.py [--dx 0.1] [--steps 60] [--repeat 3]
    python benchmarks/bench_wall_muscl.py --scene dam_break --dx 0.0075 --steps 300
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
name, dx, steps = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
scene = load_scene(name, [f"numerics.dx={dx}", "numerics.t_end=10"] + json.loads(sys.argv[4]))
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


#: per scene: (label, --set overrides) of the variant without and with MUSCL wall pairs
VARIANTS = {
    "gas_pocket_2d": (
        ("wall_muscl=False", ["phases.liquid.c0=300", "phases.liquid.dissipation_limiter=3.0",
                              "numerics.wall_muscl=false"]),
        ("wall_muscl=True", ["phases.liquid.c0=300", "phases.liquid.dissipation_limiter=3.0",
                             "numerics.wall_muscl=true"])),
    "dam_break_2d": (
        ("first-order wall", ["numerics.wall_muscl=false", "numerics.wall_approach_upwind=false",
                              "numerics.wall_standoff=0.0"]),
        ("wall treatment", [])),
}


def measure(name, dx, steps, sets):
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", RUN, name, str(dx), str(steps), json.dumps(sets)],
                         env=env, capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", choices=("gas_pocket", "dam_break"), default="gas_pocket")
    ap.add_argument("--dx", type=float, default=0.1)
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    name = args.scene + "_2d"
    variants = VARIANTS[name]
    coarse = 0.25 if name == "gas_pocket_2d" else 0.03
    for label, sets in variants:                   # fill the cache, report the compile
        r = measure(name, coarse, 1, sets)
        print(f"{label}: cache load or compile {r['load']:.1f} s", flush=True)
    best = {}
    for _ in range(args.repeat):
        for label, sets in variants:
            r = measure(name, args.dx, args.steps, sets)
            if label not in best or r["wall"] < best[label]["wall"]:
                best[label] = r
    for label, r in best.items():
        stages = r["stages"]
        rate = r["steps"] * r["n"] / r["wall"]
        print(f"{name} dx {args.dx} m, {label}: {r['n']} particles, {r['steps']} steps in "
              f"{r['wall']:.2f} s, {rate:.3g} particle-steps/s, {rate * stages:.3g} "
              f"particle-RHS/s, {r['steps'] * stages * r['pairs'] / r['wall']:.3g} pairs/s")
    (a, ra), (b, rb) = best.items()
    print(f"wall-time ratio {b} / {a}: {rb['wall'] / ra['wall']:.3f}")


if __name__ == "__main__":
    main()
