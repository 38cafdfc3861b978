"""Reading results: first pressure peak, trace metrics (rise time, pulse
width, dominant frequency), gas inside a liquid bulk, and Froude scaling of
model-scale traces back to full scale (docs/METHOD.md §4). Works on the
stored netCDF (xarray Dataset) so that sweeps and reports use the same
definitions; what is particular to a scene kind (its reference model, its
metrics) is asked of its case (cases/<kind>.py)."""
from __future__ import annotations

import math

import numpy as np

from sphimpact import theory
from sphimpact.config.scene import load_scene


def scene_of(ds):
    """The resolved Scene stored in a run file."""
    import tomllib
    return load_scene(tomllib.loads(ds.attrs["scene"]))


def reference(scene):
    """The semi-analytic first-peak reference of a scene (its case's), or None."""
    return scene.case.reference(scene)


def exact_star_state(left, right):
    """Exact (p*, u*, rho*_L, rho*_R) of two state dicts."""
    from sphimpact.physics.riemann import exact_star
    return exact_star(left["rho"], left["u"], right["rho"], right["u"],
                      left["rho0"], left["c0"], left["gamma"], left["pref"],
                      right["rho0"], right["c0"], right["gamma"], right["pref"])


def cell_widths(x, length):
    """1D cell widths of sorted positions in [0, length]: from the midpoint with
    the left neighbour (or the wall) to the one with the right neighbour."""
    x = np.asarray(x)
    edges = np.concatenate(([0.0], 0.5 * (x[1:] + x[:-1]), [length]))
    return np.diff(edges)


def first_peak(time, pressure, p0, t_ref=None):
    """(gauge peak (p - p0)/p0, its time) of a probe trace: the maximum over the
    first oscillation (t < 1.5 t_ref) when the reference peak time is known,
    else over the whole trace. NaN samples (a probe with no particle near) are
    skipped; a scene in gauge pressure (p0 = 0, liquid only) has no relative
    peak (NaN; its kind's summary gives its own)."""
    time = np.asarray(time)
    pressure = np.asarray(pressure)
    sel = time <= 1.5 * t_ref if t_ref is not None and t_ref < time[-1] else slice(None)
    ps = pressure[sel]
    if not np.any(np.isfinite(ps)):
        return math.nan, math.nan
    k = int(np.nanargmax(ps))
    peak = float((ps[k] - p0) / p0) if p0 > 0 else math.nan
    return peak, float(time[sel][k])


# --------------------------------------------------------------------------
# extrema of traces (the pocket's radius, the spring wall's pressure)

def first_extremum(v, sign):
    """Index of the first local maximum (sign +1) or minimum (-1) of v after
    its start, ignoring wiggles below 1e-3 of the range; None if there is none."""
    v = sign * np.asarray(v, dtype=float)
    if v.size < 3:
        return None
    tol = 1e-3 * (np.nanmax(v) - np.nanmin(v) or 1.0)
    best = 0
    for k in range(1, v.size):
        if v[k] > v[best]:
            best = k
        elif v[best] - v[k] > tol:
            return best if best > 0 else None
    return None


def extrema(v, sign):
    """Indices of the local maxima (sign +1) or minima (-1) of v after its
    start, with the hysteresis of first_extremum (wiggles below 1e-3 of the
    range are not extrema)."""
    v = sign * np.asarray(v, dtype=float)
    tol = 1e-3 * (np.nanmax(v) - np.nanmin(v) or 1.0) if v.size else 0.0
    out = []
    best = 0
    rising = False      # past a dip of the opposite kind since the last extremum
    for k in range(1, v.size):
        if v[k] > v[best]:
            best = k
            rising = True
        elif rising and v[best] - v[k] > tol:
            out.append(best)
            best = k
            rising = False
        elif not rising and v[k] < v[best]:
            best = k
    return out


def full_scale(time, pressure, p0, scale, rho_l_ms, rho_l_fs):
    """Model-scale trace -> full scale: t sqrt(λ), gauge pressure λ ρ_l,fs/ρ_l,ms
    (λ = 1/scale). Returns (t_fs, gauge_fs) with gauge = p - p0 in Pa."""
    ratio = 1.0 / scale
    t_fs = theory.to_full_scale_time(np.asarray(time), ratio)
    gauge = theory.to_full_scale_pressure(np.asarray(pressure) - p0, ratio, rho_l_fs, rho_l_ms)
    return t_fs, gauge


def case_metrics(ds) -> dict:
    """The kind-specific metrics of a stored run (its case's ``summary``)."""
    scene = scene_of(ds)
    return scene.case.summary(ds, scene)


def summary(ds) -> dict:
    """Index row of one stored run: status, costs, first peak and the reference."""
    attrs = ds.attrs
    row = {"status": attrs.get("status", "unknown"), "wall_time_s": float(attrs["wall_time_s"]),
           "compile_time_s": float(attrs["compile_time_s"]), "n_steps": int(attrs["n_steps"]),
           "n_particles": int(attrs["n_particles"]), "n_pairs": int(attrs.get("n_pairs", 0)),
           "effects": attrs.get("effects", ""),
           # what set the summation order (0: a run stored before it was recorded)
           "threads": int(attrs.get("threads", 0)), "mpi_ranks": int(attrs.get("mpi_ranks", 1))}
    steps = row["n_steps"] * row["n_particles"]
    row["particle_steps_per_s"] = steps / row["wall_time_s"] if row["wall_time_s"] > 0 else math.nan
    scene = scene_of(ds)
    case = scene.case
    ref = case.reference(scene)
    p0 = float(attrs["p0"])
    t = ds["time"].values
    p = ds["probe_pressure"].values[case.main_probe]
    peak, t_peak = first_peak(t, p, p0, ref.t_peak if ref else None)
    row.update(peak=peak, t_peak=t_peak)
    if ref is not None:
        ref_peak = (ref.p_peak - ref.p0) / ref.p0
        row.update(ref_peak=ref_peak, ref_t_peak=ref.t_peak, peak_error=peak / ref_peak - 1.0,
                   t_peak_error=t_peak / ref.t_peak - 1.0)
    row.update(case.summary(ds, scene))
    return row


# --------------------------------------------------------------------------
# trace and particle metrics

def rise_time(time, pressure, p0, fraction=0.1):
    """First time the gauge pressure exceeds ``fraction`` of its maximum."""
    gauge = np.asarray(pressure) - p0
    k = int(np.argmax(gauge > fraction * np.max(gauge)))
    return float(np.asarray(time)[k])


def pulse_bounds(pressure, p0, fraction=0.5):
    """Indices (a, b) of the samples bounding the first pulse: the contiguous run
    of samples around the maximum whose gauge pressure is >= ``fraction`` of it."""
    gauge = np.asarray(pressure) - p0
    k = int(np.argmax(gauge))
    above = gauge >= fraction * gauge[k]
    a = k
    while a > 0 and above[a - 1]:
        a -= 1
    b = k
    while b < len(gauge) - 1 and above[b + 1]:
        b += 1
    return a, b


def pulse_width(time, pressure, p0, fraction=0.5):
    """Duration of the first pulse above ``fraction`` of the maximum gauge pressure
    (contiguous around the maximum)."""
    t = np.asarray(time)
    a, b = pulse_bounds(pressure, p0, fraction)
    return float(t[b] - t[a])


def pulse_impulse(time, pressure, p0, fraction=0.25):
    """Impulse of the first pulse, the integral of p - p0 dt (trapezoidal rule)
    over the contiguous samples around the maximum above ``fraction`` of it.

    [choice] fraction 0.25: above the level the trace settles to after the
    pulse (the falling patch's hydrostatic head, ~13 % of the peak at its
    coarsest spacing), so the window closes; below it the integral would run
    on into the hydrostatic plateau."""
    t = np.asarray(time)
    gauge = np.asarray(pressure) - p0
    a, b = pulse_bounds(pressure, p0, fraction)
    return float(np.trapezoid(gauge[a:b + 1], t[a:b + 1])) if b > a else 0.0


def dominant_frequency(time, pressure, t_from, t_to=None):
    """Frequency (Hz) of the largest spectral peak of the pressure trace on
    [t_from, t_to], resampled uniformly, mean removed, Hann window."""
    t = np.asarray(time)
    p = np.asarray(pressure)
    t_to = t[-1] if t_to is None else t_to
    sel = (t >= t_from) & (t <= t_to)
    if sel.sum() < 16:
        return math.nan
    n = 4096
    tu = np.linspace(t[sel][0], t[sel][-1], n)
    pu = np.interp(tu, t[sel], p[sel])
    pu = (pu - pu.mean()) * np.hanning(n)
    spec = np.abs(np.fft.rfft(pu))
    freq = np.fft.rfftfreq(n, tu[1] - tu[0])
    spec[0] = 0.0
    return float(freq[int(np.argmax(spec))])


def phase_mass_errors(mass, names, markers=None) -> dict:
    """The largest relative change of each phase's mass over a run (``mass``
    (n_phase, n_time), phases ``names``): to round-off in SPH-ALE, whose mass
    fluxes are antisymmetric. A marker phase (Case.marker_phases, marker ->
    parent) is counted with its parent, since mass moves between them by
    relabelling; a phase whose mass starts at 0 is left out."""
    markers = markers or {}
    groups: dict = {}
    for k, n in enumerate(names):
        parent = markers.get(n, n)
        g = parent if parent in names else n
        groups[g] = groups.get(g, 0.0) + mass[k]
    return {g: float(np.max(np.abs(m / m[0] - 1.0))) for g, m in groups.items() if m[0] > 0.0}


def gas_in_liquid(x, y, phase, h, gas_id, walls=()):
    """Gas particles inside the liquid bulk: every neighbour within 2 h is
    liquid and no wall is within 2 h (a gas particle under liquid at a wall is
    gas trapped against the wall, not in the bulk). ``walls``: (axis, position)
    of the solid walls (a symmetry plane is not one: across it the particle's
    mirror neighbours are liquid too). Returns their indices. Particles with
    a non-finite position or h (the last snapshot of a run that failed
    unstable) are left out, as neighbours and as candidates."""
    from scipy.spatial import cKDTree
    pts = np.column_stack((x, y))
    ok = np.flatnonzero(np.all(np.isfinite(pts), axis=1) & np.isfinite(h))
    tree = cKDTree(pts[ok])
    out = []
    for i in np.flatnonzero((phase == gas_id) & np.isin(np.arange(len(phase)), ok)):
        if any(abs(pts[i, a] - pos) < 2.0 * h[i] for a, pos in walls):
            continue
        nb = [ok[j] for j in tree.query_ball_point(pts[i], 2.0 * h[i]) if ok[j] != i]
        if nb and np.all(phase[nb] != gas_id):
            out.append(int(i))
    return np.array(out, dtype=int)
