"""Benchmark: what the effects that act through the phase table cost — the
cavitation floor (docs/METHOD.md §3.6), the liquid's dissipation limiter
(low_dissipation, §2.3) and the mass-ratio limit (mass_ratio_limit, §2.8) — in
the same-phase flux loop, and the floor in the primitive-variable pass.

The 2D lattice of bench_flux_loop.py (123 x 123 = 15,129 liquid particles,
c0 = 1,500 m/s), velocities of +-1 m/s so that rho0 c0 |du| ~ 1.5 MPa puts
most pairs below p_cav = 2,339 Pa: the floor active on most pairs, against
the same loop with the floor inert (PMIN = -inf, as every scene without the
effect runs); the limiter (DLIM = 3) acting on every pair against DLIM = 0; the
mass-ratio limit set to the median pair mass ratio, so that half of the pairs
take the contact treatment, against MRAT = inf.
CPU time per call, best of 5, the variants alternated twice (the JIT compile
excluded, reported apart). Run on an idle machine; compare "inert" with the
same loop of a tree without the effects (python benchmarks/bench_flux_loop.py
same_vl_ac there) for the cost of the compares themselves.

    python benchmarks/bench_phase_table_effects.py
"""
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_flux_loop import EOS, setup  # noqa: E402

from sphimpact.engine.state import primitives  # noqa: E402
from sphimpact.physics import fluxes as F  # noqa: E402
from sphimpact.physics.eos import DLIM, MRAT, PMIN  # noqa: E402

PCAV = 2339.0
LIMITER = 3.0       # Zhang, Hu & Adams 2017


def best_time(f, args, reps):
    best = 1e9
    for _ in range(5):
        t = time.process_time()
        for _ in range(reps):
            f(*args)
        best = min(best, (time.process_time() - t) / reps)
    return best


def main():
    t0 = time.perf_counter()
    S = setup(2, 123, smooth=False)       # random u in [-1, 1] m/s
    n, k1, d = S["n"], S["k1"], 2
    dtag = np.empty((0,) * d)
    inert = np.ascontiguousarray(EOS)
    floored = inert.copy()
    floored[:, PMIN] = PCAV
    limited = inert.copy()
    limited[:, DLIM] = LIMITER
    dm, dom, dq = np.zeros(n), np.zeros(n), np.zeros((d, n))
    mass = S["rho"] * S["om"]
    ratio = np.maximum(mass[S["pi"][:k1]] / mass[S["pj"][:k1]],
                       mass[S["pj"][:k1]] / mass[S["pi"][:k1]])
    median_ratio = np.median(ratio)
    mass_limited = inert.copy()
    mass_limited[:, MRAT] = median_ratio

    def loop_args(eos):
        return (0, k1, S["pi"], S["pj"], S["rr"], S["ee"], S["av"], S["om"], S["rho"], S["u"],
                S["p"], S["c"], S["u"], S["phase"], eos, S["grad"], np.zeros(d), dm, dom, dq,
                dtag)

    F.same_vl_ac(*loop_args(inert))
    compile_s = time.perf_counter() - t0
    # how many pairs the floor acts on: the first-order acoustic star pressure
    pi, pj, ee = S["pi"][:k1], S["pj"][:k1], S["ee"][:, :k1]
    du = ((S["u"][:, pi] - S["u"][:, pj]) * ee).sum(axis=0)
    z = S["rho"][pi] * S["c"][pi]
    pstar = 0.5 * (S["p"][pi] + S["p"][pj]) + 0.5 * z * du
    print(f"2D, {n} particles, {k1} same-phase pairs; pairs below p_cav (first-order "
          f"estimate): {np.mean(pstar < PCAV):.0%}; setup + compile {compile_s:.1f} s")
    reps = max(5, int(3e6 / k1))
    variants = (("inert (PMIN = -inf, DLIM = 0)", inert),
                ("floored (p_cav = 2339 Pa)", floored),
                ("limited (dissipation_limiter = 3)", limited),
                (f"mass ratio limit {median_ratio:.6f} ({np.mean(ratio > median_ratio):.0%})",
                 mass_limited))
    for _ in range(2):
        for label, eos in variants:
            t = best_time(F.same_vl_ac, loop_args(eos), reps)
            print(f"  same_vl_ac, {label:34s}: {k1 / t / 1e6:6.2f} Mpairs/s "
                  f"({t * 1e9 / k1:.1f} ns/pair)")
    # the primitive pass: n particles, one compare each (positions unused)
    lay_y = np.zeros((2 * d + 2, n))
    lay_y[d] = S["om"]
    lay_y[d + 1] = S["rho"] * S["om"]
    lay_y[d + 2:] = S["rho"] * S["om"] * S["u"]
    out = [np.empty(n), np.empty((d, n)), np.empty(n), np.empty(n), np.empty(n)]
    for label, eos in (("inert", inert), ("floored", floored)):
        t = best_time(primitives, (lay_y, S["phase"], eos, 1.5, *out), 200)
        print(f"  primitives, floor {label:8s}: {n / t / 1e6:6.1f} M particles/s")


if __name__ == "__main__":
    main()
