"""Probes and diagnostics, sampled after every step (PHYSICS.md §2, "Wall
pressure probes"): impact peaks last ~1 ms, so output-interval sampling
would miss them.

Wall pressure: Shepard interpolation at the wall point,
    p_w = sum_j omega_j p_j W(x_w - x_j, h_j) / sum_j omega_j W(x_w - x_j, h_j).
Interface probes: the lowest particle of a phase in the vertical column
through a horizontal point (|x_a - point_a| < omega^(1/d) on each horizontal
axis; in 1D the whole tube): its height and vertical velocity.
Diagnostics: mass per phase, kinetic, potential (m g z) and barotropic
internal energy (eos.eos_internal_energy), and the health checks that stop a
run going unstable.
"""
import numpy as np
from numba import njit

from .eos import internal_energy_table
from .kernels import kernel_w

PROBE_METHOD = "shepard"
OK, NON_FINITE, NON_POSITIVE, ESCAPED, DT_COLLAPSE = 0, 1, 2, 3, 4
FAILURE_QUANTITY = {NON_FINITE: "non-finite state", NON_POSITIVE: "non-positive density or volume",
                    ESCAPED: "particle outside the domain", DT_COLLAPSE: "time step collapse"}


@njit(cache=True)
def record(y, phase, eos, rho, p, h, grav, probe_pts, iprobe, lo, hi, col, pden):
    """Probe pressures, interface probes (height, vertical velocity; iprobe
    rows: horizontal point, then phase id), mass per phase and energies into
    ``col``. With an empty ``pden`` the probe entries are the Shepard ratios;
    with one entry per probe they are the numerators and pden the
    denominators (partial sums over a rank's particles, decomposition.py).
    Returns
    (status, particle): 0 ok, 1 non-finite, 2 non-positive density/volume,
    3 particle outside the domain."""
    d = (y.shape[0] - 2) // 2
    n = y.shape[1]
    nprobe = probe_pts.shape[0]
    nphase = eos.shape[0]
    k = 0
    for pr in range(nprobe):
        num = 0.0
        den = 0.0
        for i in range(n):
            r2 = 0.0
            for a in range(d):
                r2 += (y[a, i] - probe_pts[pr, a]) ** 2
            w = y[d, i] * kernel_w(np.sqrt(r2), h[i], d)
            num += w * p[i]
            den += w
        if pden.shape[0] == nprobe:
            col[k] = num
            pden[pr] = den
        else:
            col[k] = num / den if den > 0.0 else np.nan
        k += 1
    for pr in range(iprobe.shape[0]):
        kph = int(iprobe[pr, d - 1])
        best = -1
        zbest = np.inf
        for i in range(n):
            if phase[i] != kph or y[d - 1, i] >= zbest:
                continue
            s = y[d, i] ** (1.0 / d)
            inside = True
            for a in range(d - 1):
                if abs(y[a, i] - iprobe[pr, a]) >= s:
                    inside = False
            if inside:
                best = i
                zbest = y[d - 1, i]
        if best >= 0:
            col[k] = zbest
            col[k + 1] = y[d + 2 + d - 1, best] / y[d + 1, best]
        else:
            col[k] = np.nan
            col[k + 1] = np.nan
        k += 2
    for ph in range(nphase):
        col[k + ph] = 0.0
    ke = 0.0
    pe = 0.0
    ie = 0.0
    et = internal_energy_table(eos)   # eos_internal_energy, its constants per phase
    status = 0
    bad = -1
    for i in range(n):
        m = y[d + 1, i]
        ph = phase[i]
        col[k + ph] += m
        q2 = 0.0
        for a in range(d):
            q2 += y[d + 2 + a, i] ** 2
        ke += 0.5 * q2 / m
        pe += m * grav * y[d - 1, i]
        r = rho[i]
        ie += m * (et[ph, 0] * (et[ph, 1] - 1.0 / r) + et[ph, 2] * (r ** et[ph, 4] - et[ph, 3]))
        if status == 0:
            ok = np.isfinite(m) and np.isfinite(y[d, i]) and np.isfinite(q2)
            if not ok:
                status, bad = 1, i
            elif m <= 0.0 or y[d, i] <= 0.0:
                status, bad = 2, i
            else:
                for a in range(d):
                    if y[a, i] < lo[a] or y[a, i] > hi[a] or not np.isfinite(y[a, i]):
                        status, bad = 3, i
    k += nphase
    col[k] = ke
    col[k + 1] = pe
    col[k + 2] = ie
    return status, bad


