"""Benchmark: the Verlet-list build (engine/neighbours.py) serial and on
threads (engine/threads.py build_neighbour_list_threaded), the falling patch
R1 (Table 2) at the given spacings, from its lattice with its wall ghosts.

Each thread count in its own process (NUMBA_NUM_THREADS), the numba cache warm
(the first call, a cache load or compile, reported apart); best of --repeat
builds. Prints the candidate count, the wall time per build, candidates/s and
the peak resident memory; checks that the threaded list equals the serial one.

    python benchmarks/bench_neighbour_build.py [--dx 0.1,0.05] [--threads 1,2] [--repeat 5]
"""
import argparse
import json
import os
import subprocess
import sys

RUN = r"""
import json, resource, sys, time
import numpy as np
from sphimpact.config.scene import load_scene
from sphimpact.engine.neighbours import VERLET_SKIN, build_neighbour_list
from sphimpact.engine.threads import build_neighbour_list_threaded
from sphimpact.physics.kernels import SUPPORT
from sphimpact.physics.walls import ghost_list, ghost_positions
dx, nt, repeat = float(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
scene = load_scene("falling_patch_2d", [f"numerics.dx={dx}"])
setup = scene.case.build(scene)
d = 2
x = np.ascontiguousarray(setup.y[:d])
h = np.full(x.shape[1], scene.get("numerics.eta") * dx)
phase = setup.phase.astype(np.int64)
skin = VERLET_SKIN * h.min()
gsrc, gw = ghost_list(x, SUPPORT * h.max() + skin, setup.walls)
xg = ghost_positions(x, setup.walls, gsrc, gw)
def build(cap):
    if nt == 1:
        return build_neighbour_list(x, h, phase, gsrc, gw, xg, skin, cap, 1)
    return build_neighbour_list_threaded(nt, x, h, phase, gsrc, gw, xg, skin, cap, 1)
t0 = time.perf_counter()
ref = build_neighbour_list(x, h, phase, gsrc, gw, xg, skin, 0, 1)
nl = build(0)
load = time.perf_counter() - t0
cap = nl.cand.shape[1] + nl.cand.shape[1] // 4    # the stepper's hint
same = bool(np.array_equal(nl.cand, ref.cand) and np.array_equal(nl.bounds, ref.bounds))
best = 1e30
for _ in range(repeat):
    t1 = time.perf_counter()
    build(cap)
    best = min(best, time.perf_counter() - t1)
print(json.dumps(dict(n=x.shape[1], ng=int(gsrc.shape[0]), cand=int(nl.cand.shape[1]),
                      wall=best, load=load, same=same,
                      rss=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)))
"""


def measure(dx, threads, repeat):
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
    out = subprocess.run([sys.executable, "-c", RUN, str(dx), str(threads), str(repeat)],
                         env=env, capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", default="0.1,0.05")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"{'dx':>6} {'thr':>3} {'particles':>9} {'ghosts':>6} {'candidates':>10} "
          f"{'build ms':>9} {'M cand/s':>8} {'speedup':>7} {'load s':>6} {'RSS MB':>7} same")
    for dx in (float(v) for v in args.dx.split(",")):
        base = None
        for nt in (int(v) for v in args.threads.split(",")):
            r = measure(dx, nt, args.repeat)
            base = base or r["wall"]
            print(f"{dx:6g} {nt:3d} {r['n']:9d} {r['ng']:6d} {r['cand']:10d} "
                  f"{1e3 * r['wall']:9.1f} {r['cand'] / r['wall'] / 1e6:8.2f} "
                  f"{base / r['wall']:7.2f} {r['load']:6.1f} {r['rss'] / 2**20:7.0f} "
                  f"{r['same']}", flush=True)


if __name__ == "__main__":
    main()
