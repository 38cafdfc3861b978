"""2D falling liquid patch (docs/METHOD.md §8.2; Guilcher et al. 2010, Table 2):
a closed tank full of gas, a liquid rectangle above the floor at rest at
uniform p0, falling under gravity onto the floor through the gas layer.
x horizontal with the centre line at x = 0, y up; ``geometry.symmetry``
models the half tank x >= 0 with a symmetry plane (slip wall) at x = 0.
Probes: pressure at the bottom centre and under the patch edge; height and
vertical velocity of the liquid's lower interface on the centre line."""
from __future__ import annotations

import math

from sphimpact.cases.base import Case
from sphimpact.config.specs import LENGTH, Bool, err

GEOMETRY = ("tank_width", "tank_height", "patch_width", "patch_height", "drop_height")


class FallingPatch2D(Case):
    kind = "falling_patch_2d"
    dim = 2
    refinable = True
    fixed_phases = ("gas", "liquid")
    specs = {**{f"geometry.{k}": LENGTH for k in GEOMETRY}, "geometry.symmetry": Bool()}
    impact_height = "geometry.patch_height"
    report_sections = (
        ("Bottom pressure at full scale (paper Figs 8-9)",
         "sphimpact.report.falling_patch:section_pressure"),
        ("Interface velocity on the centre line (paper Fig. 7)",
         "sphimpact.report.falling_patch:section_velocity"),
        ("Particles (paper Fig. 10)", "sphimpact.report.falling_patch:section_particles"),
        ("Pressure and velocity fields (paper Figs 8 and 13)",
         "sphimpact.report.falling_patch:section_fields"),
        ("Filling ratio and conservation", "sphimpact.report.falling_patch:section_filling"),
        ("Convergence of the bottom-centre peak (docs/METHOD.md \u00a78.2)",
         "sphimpact.report.falling_patch:section_convergence"),
        ("Cost of accuracy: differences from the finest run against wall time",
         "sphimpact.report.falling_patch:section_cost"),
    )

    def check(self, data):
        """The patch must fit in the tank with gas all round it; dx must divide
        every length (particles sit on one lattice)."""
        geo, num, sc = data["geometry"], data["numerics"], data["scene"]
        W, H = geo["tank_width"], geo["tank_height"]
        w, hp, z0 = geo["patch_width"], geo["patch_height"], geo["drop_height"]
        if w >= W:
            raise err("geometry.patch_width", f"must be smaller than geometry.tank_width = {W!r} m "
                                              f"(got {w!r}): gas must surround the patch")
        if z0 + hp >= H:
            raise err("geometry.drop_height", f"patch top (drop_height + patch_height = "
                                              f"{z0 + hp:.6g} m) must lie below geometry.tank_height "
                                              f"= {H!r} m")
        if sc["init"] != "uniform":
            raise err("scene.init", 'falling_patch_2d starts at rest at uniform p0 (the patch is '
                                    'in free fall); set init = "uniform"')
        dx = num["dx"]
        half = 0.5 if geo["symmetry"] else 1.0
        lengths = {"geometry.tank_width": W * half, "geometry.tank_height": H,
                   "geometry.patch_width": w * half, "geometry.patch_height": hp,
                   "geometry.drop_height": z0, "geometry.tank_width - geometry.patch_width":
                   (W - w) * half, "geometry.tank_height - drop_height - patch_height": H - z0 - hp}
        for name, length in lengths.items():
            n = round(length / dx)
            if abs(n * dx - length) > 1e-9 * length:
                what = f"half of {name}" if half < 1 and "width" in name else name
                raise err("numerics.dx", f"must divide every length of the tank and the patch "
                                         f"({what} = {length:.6g} m is not a multiple of {dx!r} m)")
        return [(k, v) for k, v in lengths.items() if k != "geometry.tank_width"]

    @staticmethod
    def lattice_box(geo):
        """(lo, hi) of the particle lattice: the tank, or its half x >= 0."""
        W, H = geo["tank_width"], geo["tank_height"]
        return (0.0 if geo["symmetry"] else -0.5 * W, 0.0), (0.5 * W, H)

    def build(self, scene):
        import numpy as np

        from sphimpact.cases.setup import (Probe, Setup, builder_inputs, densities, pack_state,
                                           scene_lattice)
        from sphimpact.physics.eos import PREF
        g, dx, grav, phases, table = builder_inputs(scene)
        ig, il = scene.phases.index("gas"), scene.phases.index("liquid")
        W, H = g["tank_width"], g["tank_height"]
        w, hp, z0 = g["patch_width"], g["patch_height"], g["drop_height"]
        x_lo = 0.0 if g["symmetry"] else -0.5 * W
        # the lattice, graded in the [refine] boxes (cells split inside the patch
        # or the gas only: its faces are coarse cell faces, check())
        x, omega = scene_lattice(scene, *self.lattice_box(g), table)
        inside = (np.abs(x[0]) < 0.5 * w) & (x[1] > z0) & (x[1] < z0 + hp)
        phase = np.where(inside, il, ig).astype(np.int64)
        p0 = table[ig, PREF]    # gas p0 = K
        rho = densities(table, phase, np.full(x.shape[1], p0))
        e0, e1 = np.array([1.0, 0.0]), np.array([0.0, 1.0])
        zero = np.zeros(2)
        walls = np.array([[[x_lo, 0.0], e0, zero],          # centre plane (symmetry) or left wall
                          [[0.5 * W, 0.0], -e0, zero],      # right wall
                          [[0.0, 0.0], e1, zero],           # floor
                          [[0.0, H], -e1, zero]])           # roof
        probes = [Probe("bottom_centre", np.array([0.0, 0.0]), e1),
                  Probe("bottom_patch_edge", np.array([0.5 * w, 0.0]), e1)]
        rho_l = phases[il]["rho0"]
        impact = rho_l * grav * hp / p0 if grav > 0 else float("nan")
        return Setup(pack_state(x, omega, rho * omega, np.zeros_like(x)), phase, table,
                     list(scene.phases), walls, probes, np.array([x_lo, 0.0]),
                     np.array([0.5 * W, H]), p0, impact,
                     interface_probes=[("centre_line", np.array([0.0]), il)],
                     wall_names=self.wall_names(scene.data))

    # ------------------------------------------------------------ analysis
    @staticmethod
    def free_fall(scene):
        """(touch-down time, touch-down speed) of the patch in free fall from the
        drop height (no gas): t = sqrt(2 h / g), v = g t."""
        g = scene.get("scene.gravity")
        t = math.sqrt(2.0 * scene.get("geometry.drop_height") / g)
        return t, g * t

    def wall_names(self, data):
        return ["centre" if data["geometry"]["symmetry"] else "left", "right", "floor", "roof"]

    @staticmethod
    def solid_walls(scene):
        """(axis, position) of the solid walls of the tank (the symmetry plane is
        not one)."""
        W, H = scene.get("geometry.tank_width"), scene.get("geometry.tank_height")
        walls = [(0, 0.5 * W), (1, 0.0), (1, H)]
        if not scene.get("geometry.symmetry"):
            walls.append((0, -0.5 * W))
        return walls

    def summary(self, ds, scene):
        """Acceptance quantities of a falling-patch run (model-scale units).

        v_04: interface velocity on the centre line at 0.4 s full-scale time
        (0.4/sqrt(lambda) model scale) and its error against free fall; rise
        time of the bottom-centre pressure (10 % of its maximum); gauge peak and
        its time; pulse width at half maximum; the pulse's impulse, the integral
        of p - p0 dt above a quarter of the peak (analysis.pulse_impulse, Pa s);
        the gas layer left under the
        liquid at the centre line at the end (interface height and gas particles
        below it); gas particles inside the liquid bulk at the end
        (analysis.gas_in_liquid); the minimum filling ratio; the largest
        relative change of a phase's mass."""
        if "interface_velocity" not in ds:
            return {}
        import numpy as np

        from sphimpact.workflow.analysis import (gas_in_liquid, phase_mass_errors, pulse_impulse,
                                                 pulse_width, rise_time)
        lam = 1.0 / scene.get("scene.scale")
        g = scene.get("scene.gravity")
        t = ds["time"].values
        p0 = float(ds.attrs["p0"])
        p = ds["probe_pressure"].values[0]      # bottom centre
        vz = ds["interface_velocity"].values[0]
        zi = ds["interface_height"].values[0]
        t04 = 0.4 / math.sqrt(lam)
        v04 = float(np.interp(t04, t, vz)) if t[-1] >= t04 else math.nan   # (no clamping)
        row = {"v_interface_04": v04, "free_fall_04": -g * t04,
               "free_fall_error_04": v04 / (-g * t04) - 1.0}
        row["rise_time"] = rise_time(t, p, p0)
        k = int(np.argmax(p))
        row["peak_gauge_Pa"] = float(p[k] - p0)
        row["t_peak"] = float(t[k])
        row["pulse_width"] = pulse_width(t, p, p0)
        row["impulse"] = pulse_impulse(t, p, p0)
        row["interface_height_end"] = float(zi[-1])
        ph = ds["phase"].values[-1]
        xs, ys = ds["x"].values[-1], ds["y"].values[-1]
        names = [str(n) for n in ds["phase_name"].values]
        gas_id = names.index("gas")
        dx = scene.get("numerics.dx")
        col = np.abs(xs) < 2.0 * dx
        row["gas_under_liquid_end"] = int(np.sum(col & (ph == gas_id) & (ys < zi[-1])))
        row["gas_in_liquid_end"] = int(len(gas_in_liquid(xs, ys, ph, ds["h"].values[-1], gas_id,
                                                         self.solid_walls(scene))))
        if "filling_min" in ds:
            row["filling_min"] = float(np.nanmin(ds["filling_min"].values))
        if "filling_min_bulk" in ds:     # away from walls and the interface (METHOD §3.4)
            row["filling_min_bulk"] = float(np.nanmin(ds["filling_min_bulk"].values))
        row["mass_error"] = max(phase_mass_errors(ds["phase_mass"].values, names).values())
        return row


CASE = FallingPatch2D()
