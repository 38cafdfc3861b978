"""1D gas column (docs/METHOD.md §8.1; Guilcher et al. 2010, Table 1): a closed
vertical tube, gas / liquid / gas from the bottom, at rest at p0; gravity
pulls the liquid onto the lower gas pocket. Probes: pressure at the bottom
and top walls. Reference: the semi-analytic closed-tube piston model
(sphimpact.theory, docs/METHOD.md §5)."""
from __future__ import annotations

from sphimpact.cases.base import Case
from sphimpact.config.specs import LENGTH

SEGMENTS = ("gas_below", "liquid", "gas_above")   # bottom to top


class GasColumn1D(Case):
    kind = "gas_column_1d"
    dim = 1
    fixed_phases = ("gas", "liquid")
    specs = {f"geometry.{k}": LENGTH for k in SEGMENTS}
    impact_height = "geometry.liquid"
    report_sections = (
        ("Froude scaling: full-scale traces (paper Fig. 4)",
         "sphimpact.report.gas_column:section_froude"),
        ("First peak against the impact number (paper Fig. 5)",
         "sphimpact.report.gas_column:section_impact"),
        ("Convergence (paper Fig. 3)", "sphimpact.report.convergence:section_convergence"),
        ("Cost of accuracy", "sphimpact.report.cost:section_cost"),
        ("Spring-mounted wall against the spring-wall piston model",
         "sphimpact.report.spring_wall:section_spring_wall"),
    )

    def check(self, data):
        return [(f"geometry.{k}", data["geometry"][k]) for k in SEGMENTS]

    def wall_names(self, data):
        return ["bottom", "top"]

    def particle_count(self, data):
        dx = data["numerics"]["dx"]
        return sum(self.count(data["geometry"][k], dx) for k in SEGMENTS)

    def build(self, scene):
        import numpy as np

        from sphimpact.cases.setup import (Probe, Setup, builder_inputs, densities,
                                           hydrostatic_pressure, pack_state)
        from sphimpact.errors import InputError
        from sphimpact.physics.eos import PREF
        g, dx, grav, phases, table = builder_inputs(scene)
        ig, il = scene.phases.index("gas"), scene.phases.index("liquid")
        xs, ph = [], []
        z0 = 0.0
        for length, k in ((g["gas_below"], ig), (g["liquid"], il), (g["gas_above"], ig)):
            n = int(round(length / dx))
            if abs(n * dx - length) > 1e-9 * length:
                raise InputError("numerics.dx", f"must divide every segment length "
                                 f"(geometry segment {length} m is not a multiple of {dx} m)")
            xs.append(z0 + (np.arange(n) + 0.5) * dx)
            ph.append(np.full(n, k))
            z0 += length
        x = np.concatenate(xs)[None, :]
        phase = np.concatenate(ph).astype(np.int64)
        top = z0
        p0 = table[ig, PREF]  # gas p0 = K
        if scene.data["scene"]["init"] == "hydrostatic" and grav > 0:
            p = hydrostatic_pressure(x[0], phase, table, grav, top, p0)
        else:
            p = np.full(x.shape[1], p0)
        rho = densities(table, phase, p)
        omega = np.full(x.shape[1], dx)
        walls = np.array([[[0.0], [1.0], [0.0]], [[top], [-1.0], [0.0]]])
        probes = [Probe("bottom", np.array([0.0]), np.array([1.0])),
                  Probe("top", np.array([top]), np.array([-1.0]))]
        rho_l = phases[il]["rho0"]
        impact = rho_l * grav * g["liquid"] / p0 if grav > 0 else float("nan")
        return Setup(pack_state(x, omega, rho * omega, np.zeros_like(x)), phase, table,
                     list(scene.phases), walls, probes, np.array([0.0]), np.array([top]),
                     p0, impact, wall_names=self.wall_names(scene.data))

    def reference(self, scene):
        """The closed-tube piston model of the scene (None without gravity); on a
        spring-mounted bottom wall, the spring-wall piston model (spring_model)."""
        if scene.get("scene.gravity") <= 0:
            return None
        if scene.data.get("wall"):
            return self.spring_model(scene)
        from sphimpact import theory
        g = scene.data["geometry"]
        gas = scene.data["phases"]["gas"]
        return theory.gas_column_reference(
            g["gas_below"], g["liquid"], g["gas_above"], scene.data["phases"]["liquid"]["rho0"],
            gas["rho0"], gas["c0"], gas["gamma"], g=scene.get("scene.gravity"), top="closed")


    # ------------------------------------------------------------ spring wall
    def spring_model(self, scene, t=None):
        """The spring-wall piston model (docs/METHOD.md §5.5) of a scene whose
        bottom wall is spring-mounted, sampled at ``t`` (default 20,001 times
        to t_end), with the attributes of the fixed-wall reference: p0, p_peak
        and t_peak (the first maximum of the bottom pressure), period,
        pressure(t) (interpolated)."""
        import numpy as np

        from sphimpact import theory
        from sphimpact.theory import perfect_gas_p0
        g = scene.data["geometry"]
        gas = scene.data["phases"]["gas"]
        w = scene.data["wall"]
        if w["name"] != "bottom":
            return None
        p0 = perfect_gas_p0(gas["rho0"], gas["c0"], gas["gamma"])
        if t is None:
            t = np.linspace(0.0, scene.get("numerics.t_end"), 20001)
        sol = theory.spring_wall_piston(
            t, g["gas_below"], g["liquid"], g["gas_above"], scene.data["phases"]["liquid"]["rho0"],
            p0, gas["gamma"], w["mass"], w["stiffness"], w.get("damping", 0.0),
            g=scene.get("scene.gravity"), top="closed")
        from types import SimpleNamespace

        from sphimpact.workflow.analysis import first_extremum
        tt, pb = np.asarray(t, dtype=float), sol.p_b
        k = first_extremum(pb, +1)
        k = int(np.argmax(pb)) if k is None else k      # (a run ending before the peak)
        # the interface of the fixed-wall reference (theory.gas_column_reference):
        # p0, p_peak, t_peak, pressure(t), period (the first peak is at half of it,
        # as the motion starts at rest)
        return SimpleNamespace(**{f: getattr(sol, f) for f in sol.__dataclass_fields__},
                               p0=p0, p_peak=float(pb[k]), t_peak=float(tt[k]),
                               period=2.0 * float(tt[k]),
                               pressure=lambda x: np.interp(x, tt, pb))

    def summary(self, ds, scene):
        """On a spring-mounted bottom wall: the first two maxima of the bottom
        pressure and minima of the wall displacement against the spring-wall
        model (relative errors of the gauge peak, its time, the displacement
        and its time), and the wall's energy balance: max |E_w - E_w0 - (W - D)|
        over the largest |W|, and the largest rise of fluid + wall energy over
        the largest kinetic energy."""
        if not scene.data.get("wall") or "spring_displacement" not in ds:
            return {}
        import numpy as np

        from sphimpact.physics.spring_wall import wall_energy
        t = ds["time"].values
        ref = self.spring_model(scene, t)
        if ref is None:
            return {}
        p0 = float(ds.attrs["p0"])
        p = ds["probe_pressure"].values[0]
        s = ds["spring_displacement"].values
        out = {}
        for n, (i, j) in enumerate(zip(_window_extrema(p, +1), _window_extrema(ref.p_b, +1))):
            out[f"peak{n + 1}_error"] = float((p[i] - p0) / (ref.p_b[j] - p0) - 1.0)
            out[f"peak{n + 1}_time_error"] = float(t[i] / t[j] - 1.0)
        for n, (i, j) in enumerate(zip(_window_extrema(s, -1), _window_extrema(ref.s, -1))):
            out[f"recession{n + 1}"] = float(s[i])
            out[f"recession{n + 1}_error"] = float(s[i] / ref.s[j] - 1.0)
            out[f"recession{n + 1}_time_error"] = float(t[i] / t[j] - 1.0)
        ew = wall_energy(scene.data["wall"], p0, s, ds["spring_velocity"].values)
        work = ds["spring_work"].values
        diss = ds["spring_dissipated"].values
        out["wall_balance"] = float(np.max(np.abs(ew - ew[0] - (work - diss)))
                                    / max(np.max(np.abs(work)), 1e-300))
        ef = (ds["kinetic_energy"].values + ds["potential_energy"].values
              + ds["internal_energy"].values)
        total = ef + ew + diss
        out["energy_rise"] = float(np.max(total - total[0]) / np.max(ds["kinetic_energy"].values))
        out["work_end"] = float(work[-1])
        out["dissipated_end"] = float(diss[-1])
        out["fluid_energy_change_end"] = float(ef[-1] - ef[0])
        return out


def _window_extrema(y, sign, n=2):
    """Indices of the first n maxima (sign +1) or minima (-1) of y, one per
    half-period of the slow mode: the extreme of y in each window between
    crossings of its mean (the acoustic ripples on the piston curve are not
    extrema, which workflow/analysis.extrema's hysteresis would count)."""
    import numpy as np
    y = sign * np.asarray(y, dtype=float)
    hi, lo = np.nanmax(y), np.nanmin(y)
    mid = 0.5 * (hi + lo)
    above = y > mid
    edges = np.flatnonzero(np.diff(above.astype(int)) != 0) + 1
    bounds = np.concatenate(([0], edges, [y.size]))
    out = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        if not above[a] or b - a < 2:
            continue
        k = a + int(np.argmax(y[a:b]))
        # a window above the mean, complete or (at the end of the run) clearly past its extreme
        if b < y.size or (k < y.size - 1 and y[-1] < y[k] - 0.25 * (hi - lo)):
            out.append(k)
        if len(out) == n:
            break
    return out


CASE = GasColumn1D()
