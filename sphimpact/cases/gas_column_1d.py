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
        """The closed-tube piston model of the scene (None without gravity)."""
        if scene.get("scene.gravity") <= 0:
            return None
        from sphimpact import theory
        g = scene.data["geometry"]
        gas = scene.data["phases"]["gas"]
        return theory.gas_column_reference(
            g["gas_below"], g["liquid"], g["gas_above"], scene.data["phases"]["liquid"]["rho0"],
            gas["rho0"], gas["c0"], gas["gamma"], g=scene.get("scene.gravity"), top="closed")


CASE = GasColumn1D()
