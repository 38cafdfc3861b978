"""How much per-level (multi-rate) time stepping could save, read off stored runs.

Each particle's own acoustic limit dt_i = C h_i / c_i (the stepper's rule,
engine/rk.py acoustic_time_step, without the small |u - v0| term, and the
gravity limit 0.25 sqrt(h_i / g) where it is smaller) at every snapshot of a
run. A multi-rate scheme steps particle i with dt_min 2^l_i, l_i = floor(log2(dt_i /
dt_min)) capped at L - 1 levels, so a global step costs sum_i 2^-l_i particle
updates instead of n: the ideal speed-up is n / sum_i 2^-l_i (an upper bound:
it ignores the extra work at level interfaces, the partners' interpolated
states and the synchronisation). Printed per run and snapshot: dt_min, where it
is set (phase, h), the median dt_i / dt_min, and the ideal speed-up with 2 and
with 8 levels; then the speed-up averaged over the run's snapshots (weighted by
the global steps each interval takes, ~1/dt_min).

    python benchmarks/multirate_potential.py RUN.nc [RUN.nc ...]
"""
import argparse
import sys
from pathlib import Path

import numpy as np
import xarray as xr

from sphimpact.cases.setup import builder_inputs
from sphimpact.physics.eos import C0, GAMMA, RHO0, eos_sound_speed
from sphimpact.workflow.analysis import scene_of


def particle_dt(ph, rho, h, eos, cfl, g):
    """Each particle's acoustic (and gravity) limit of one snapshot."""
    dt = cfl * h / eos_sound_speed(rho, eos[ph, RHO0], eos[ph, C0], eos[ph, GAMMA])
    if g > 0:
        dt = np.minimum(dt, 0.25 * np.sqrt(h / g))
    return dt


def speedup(dt, levels):
    lv = np.minimum(np.floor(np.log2(dt / dt.min())), levels - 1)
    return dt.size / np.sum(2.0 ** -lv)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    args = ap.parse_args()
    for path in args.runs:
        with xr.open_dataset(path, decode_times=False) as ds:
            sc = scene_of(ds)
            eos = builder_inputs(sc)[-1]      # the phase table (no particles built)
            num = sc.data["numerics"]
            cfl = float(num["cfl"])
            g = float(sc.data["scene"].get("gravity", 0.0))
            names = list(ds["phase"].attrs.get("flag_meanings", "").split())
            print(f"{path.name}: {sc.data['scene'].get('name', '')}, dx {num['dx']} m, "
                  f"{num['integrator']} C = {cfl}, {ds.sizes['particle']} particles"
                  + (", graded lattice" if "refine" in sc.data else ""))
            st = ds["snapshot_time"].values
            phases = ds["phase"].values.astype(int)        # each field read once
            rhos, hs = ds["rho"].values, ds["h"].values
            w2 = w8 = wsum = 0.0
            for k, t in enumerate(st):
                ph, h = phases[k], hs[k]
                dt = particle_dt(ph, rhos[k], h, eos, cfl, g)
                i = int(np.argmin(dt))
                s2, s8 = speedup(dt, 2), speedup(dt, 8)
                where = names[ph[i]] if ph[i] < len(names) else str(ph[i])
                print(f"  t = {t:6.3f} s: dt_min {dt[i]:.3e} s ({where}, h {h[i]:.4f} m), "
                      f"median dt_i/dt_min {np.median(dt) / dt[i]:5.2f}, ideal speed-up "
                      f"{s2:4.2f} (2 levels) {s8:4.2f} (8 levels)")
                wgt = 1.0 / dt[i]
                w2 += wgt / s2
                w8 += wgt / s8
                wsum += wgt
            print(f"  over the run: ideal speed-up {wsum / w2:.2f} (2 levels), "
                  f"{wsum / w8:.2f} (8 levels)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
