"""Reading results: first pressure peak, semi-analytic reference of a scene,
and Froude scaling of model-scale traces back to full scale (PHYSICS.md §3-4).
Works on the stored netCDF (xarray Dataset) so that sweeps and reports use
the same definitions."""
from __future__ import annotations

import math

import numpy as np

from . import theory
from .scene import load_scene


def scene_of(ds):
    """The resolved Scene stored in a run file."""
    import tomllib
    return load_scene(tomllib.loads(ds.attrs["scene"]))


def reference(scene):
    """Semi-analytic closed-tube piston model of a gas-column scene (None otherwise)."""
    if scene.kind != "gas_column_1d" or scene.get("scene.gravity") <= 0:
        return None
    g = scene.data["geometry"]
    gas = scene.data["phases"]["gas"]
    return theory.gas_column_reference(
        g["gas_below"], g["liquid"], g["gas_above"], scene.data["phases"]["liquid"]["rho0"],
        gas["rho0"], gas["c0"], gas["gamma"], g=scene.get("scene.gravity"), top="closed")


def shock_tube_exact_states(scene):
    """(left, right) state dicts of a shock-tube scene for riemann.riemann_profile,
    with the engine's p_ref rule (setups.resolved_phases)."""
    from .riemann import state_from_pressure
    from .setups import resolved_phases
    phases = dict(zip(scene.phases, resolved_phases(scene)))
    out = []
    for side in ("left", "right"):
        st = scene.data[side]
        ph = phases[st["phase"]]
        out.append(state_from_pressure(st["p"], ph["rho0"], ph["c0"], ph["gamma"],
                                       ph["p_ref"], u=st["u"]))
    return tuple(out)


def exact_star_state(left, right):
    """Exact (p*, u*, rho*_L, rho*_R) of two state dicts."""
    from .riemann import exact_star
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
    else over the whole trace."""
    time = np.asarray(time)
    pressure = np.asarray(pressure)
    sel = time <= 1.5 * t_ref if t_ref is not None and t_ref < time[-1] else slice(None)
    k = int(np.argmax(pressure[sel]))
    return float((pressure[sel][k] - p0) / p0), float(time[sel][k])


def full_scale(time, pressure, p0, scale, rho_l_ms, rho_l_fs):
    """Model-scale trace -> full scale: t sqrt(λ), gauge pressure λ ρ_l,fs/ρ_l,ms
    (λ = 1/scale). Returns (t_fs, gauge_fs) with gauge = p - p0 in Pa."""
    ratio = 1.0 / scale
    t_fs = theory.to_full_scale_time(np.asarray(time), ratio)
    gauge = theory.to_full_scale_pressure(np.asarray(pressure) - p0, ratio, rho_l_fs, rho_l_ms)
    return t_fs, gauge


def summary(ds) -> dict:
    """Index row of one stored run: status, costs, first peak and the reference."""
    attrs = ds.attrs
    row = {"status": attrs.get("status", "unknown"), "wall_time_s": float(attrs["wall_time_s"]),
           "compile_time_s": float(attrs["compile_time_s"]), "n_steps": int(attrs["n_steps"]),
           "n_particles": int(attrs["n_particles"]), "n_pairs": int(attrs.get("n_pairs", 0)),
           "effects": attrs.get("effects", "")}
    steps = row["n_steps"] * row["n_particles"]
    row["particle_steps_per_s"] = steps / row["wall_time_s"] if row["wall_time_s"] > 0 else math.nan
    scene = scene_of(ds)
    ref = reference(scene)
    p0 = float(attrs["p0"])
    t = ds["time"].values
    p = ds["probe_pressure"].values[0]
    peak, t_peak = first_peak(t, p, p0, ref.t_peak if ref else None)
    row.update(peak=peak, t_peak=t_peak)
    if ref is not None:
        ref_peak = (ref.p_peak - ref.p0) / ref.p0
        row.update(ref_peak=ref_peak, ref_t_peak=ref.t_peak, peak_error=peak / ref_peak - 1.0,
                   t_peak_error=t_peak / ref.t_peak - 1.0)
    return row
