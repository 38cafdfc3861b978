"""Benchmark: the speed of one node: particles in cell order (memory
locality) and the threaded passes, before and after, in one run.

The 2D falling patch (Table 2, R1) at the given spacings, stepped for a fixed
number of RK steps from its initial lattice, with the particles

  * ``lattice``:  in the order the case builds them (columns of the lattice,
    already local), and
  * ``shuffled``: in a random order (what the storage order degrades to once
    the flow has mixed the particles, the worst case),

on 1 and 2 threads (``--threads``, NUMBA_NUM_THREADS per process), each
measurement in its own process with a warm numba cache (the JIT load is
reported apart). With ``--baseline DIR`` (a checkout of an earlier commit,
e.g. one made with ``git worktree add``) every measurement is also made
with that code, alternating, in the same run: the code before the cell-order
sort keeps the shuffled order, the current code re-sorts the particles into
cell order at its first Verlet-list build (engine/neighbours.py cell_order).

Prints per case: wall time of the steps, particle-steps/s, particle-RHS/s
(steps x RK stages x particles / s), pairs/s (interacting pairs x stages x
steps / s) and the peak resident memory.

    python benchmarks/bench_node.py [--dx 0.1,0.05] [--steps 40] [--repeat 3]
        [--threads 1,2] [--orders lattice,shuffled] [--baseline DIR]
"""
import argparse
import json
import os
import subprocess
import sys

RUN = r"""
import json, os, resource, sys, time
if os.environ.get("SPHIMPACT_CODE"):     # an earlier checkout instead of the installed one
    sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in repr(f).lower()]
    sys.path.insert(0, os.environ["SPHIMPACT_CODE"])
import dataclasses
import numpy as np
from sphimpact.config.scene import load_scene
from sphimpact.engine.assembly import Engine
from sphimpact.engine.integrator import INTEGRATORS
dx, steps, order = float(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
scene = load_scene("falling_patch_2d", [f"numerics.dx={dx}", "numerics.t_end=10"])
setup = scene.case.build(scene)
if order == "shuffled":
    perm = np.random.default_rng(1).permutation(setup.y.shape[1])
    setup = dataclasses.replace(setup, y=np.ascontiguousarray(setup.y[:, perm]),
                                phase=np.ascontiguousarray(setup.phase[perm]))
eng = Engine(scene, setup)
rows = eng.rows
y = setup.y.copy()
buf = np.empty((rows.n, steps + 8))
t0 = time.perf_counter()
eng.warm_up(y, buf)                       # cache load (or compile), apart
t1 = time.perf_counter()
dt = eng.dt(y)
eng.advance(y, 10.0, 1e-6 * dt, buf, budget=steps)
t2 = time.perf_counter()
stages = len(INTEGRATORS[scene.get("numerics.integrator")].b)
print(json.dumps(dict(load=t1 - t0, wall=t2 - t1, steps=eng.step, n=y.shape[1], pairs=eng.pairs,
                      stages=stages, rss=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)))
"""


def measure(dx, steps, order, code=None, threads=2):
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
    env.pop("SPHIMPACT_CODE", None)
    if code:
        env["SPHIMPACT_CODE"] = code
    out = subprocess.run([sys.executable, "-c", RUN, str(dx), str(steps), order], env=env,
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", default="0.1,0.05")
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--orders", default="lattice,shuffled")
    ap.add_argument("--baseline", default=None, help="checkout of the code to compare with")
    args = ap.parse_args()
    codes = [("current", None)] + ([("baseline", os.path.abspath(args.baseline))]
                                   if args.baseline else [])
    threads = [int(v) for v in args.threads.split(",")]
    for name, code in codes:                      # warm each code's cache
        for nt in threads:
            measure(0.25, 1, "lattice", code, nt)
    for dx in [float(v) for v in args.dx.split(",")]:
        for order in args.orders.split(","):
            best = {}
            for _ in range(args.repeat):          # alternate codes and threads, keep the best
                for nt in threads:
                    for name, code in codes:
                        r = measure(dx, args.steps, order, code, nt)
                        key = (name, nt)
                        if key not in best or r["wall"] < best[key]["wall"]:
                            best[key] = r
            for (name, nt), r in best.items():
                rate = r["steps"] * r["n"] / r["wall"]
                one = best.get((name, threads[0]))
                print(f"dx {dx} m, {order:8s}, {name:8s}, {nt} thread(s): {r['n']} particles, "
                      f"{r['steps']} steps in {r['wall']:.2f} s (cache load {r['load']:.2f} s "
                      f"apart), {rate:.3g} particle-steps/s, {rate * r['stages']:.3g} "
                      f"particle-RHS/s, {r['steps'] * r['stages'] * r['pairs'] / r['wall']:.3g} "
                      f"pairs/s, x{one['wall'] / r['wall']:.2f} over {threads[0]} thread(s), "
                      f"peak RSS {r['rss'] / 2**20:.0f} MiB", flush=True)


if __name__ == "__main__":
    main()
