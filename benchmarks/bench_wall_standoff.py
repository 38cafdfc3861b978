"""Benchmark: the cost of the wall standoff (numerics.wall_standoff,
physics/walls.py wall_standoff, docs/METHOD.md §3.2) next to one RHS stage.

The wave impact scene at the given spacing: its initial state stepped for
--steps RK4 steps (4 stages each) with the standoff on, and the standoff
pass alone timed --repeat times on the same particles with a random
transport velocity (every particle approaching some wall: the worst case).
The JIT load (warm_up) is reported apart. Prints wall times per stage and
per standoff pass, their ratio and particle-stages/s.

    python benchmarks/bench_wall_standoff.py [--dx 0.1] [--steps 20] [--repeat 200]
"""
import argparse
import time

import numpy as np

from sphimpact.config.scene import load_scene
from sphimpact.engine.assembly import Engine
from sphimpact.physics.walls import wall_standoff


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", type=float, default=0.1)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=200)
    a = ap.parse_args()
    sc = load_scene("wave_impact_2d", {"numerics.dx": a.dx})
    setup = sc.case.build(sc)
    eng = Engine(sc, setup)
    y = setup.y.copy()
    n = y.shape[1]
    buf = np.empty((eng.rows.n, a.steps + 8))
    t0 = time.perf_counter()
    eng.warm_up(y, buf)
    t1 = time.perf_counter()
    x = np.ascontiguousarray(y[:2])
    omega = np.ascontiguousarray(y[2])
    v0 = np.random.default_rng(0).normal(size=(2, n))
    walls = np.ascontiguousarray(setup.walls, dtype=float)
    f = sc.get("numerics.wall_standoff")
    wall_standoff(x, omega, walls, f, v0.copy())           # (compiled or loaded here)
    t2 = time.perf_counter()
    for _ in range(a.repeat):
        wall_standoff(x, omega, walls, f, v0)
    t3 = time.perf_counter()
    dt = eng.dt(y)
    t4 = time.perf_counter()
    eng.advance(y, 10.0, 1e-6 * dt, buf, budget=a.steps)
    t5 = time.perf_counter()
    stage = (t5 - t4) / (4 * eng.step)
    per = (t3 - t2) / a.repeat
    print(f"wave_impact_2d dx={a.dx}: {n} particles, {walls.shape[0]} walls, standoff f={f}")
    print(f"  JIT load {t1 - t0:.2f} s")
    print(f"  RHS stage {stage * 1e3:.2f} ms ({n / stage:.3g} particle-stages/s, "
          f"{eng.step} steps)")
    print(f"  standoff pass {per * 1e6:.1f} us = {per / stage:.2%} of a stage")


if __name__ == "__main__":
    main()
