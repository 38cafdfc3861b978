"""2D tank at rest, liquid only (docs/METHOD.md §8.7): a water layer of depth
``geometry.water_depth`` filling a closed tank ``tank_length`` wide and
``tank_height`` high, in hydrostatic equilibrium under a free surface at the
ambient pressure (gauge pressures, p_ref = 0). It must stay at rest: the
check of the free surface, the floor and the walls of the liquid-only mode
before the dam break. Probe: floor pressure at the centre (rho g depth)."""
from __future__ import annotations

from sphimpact.cases.base import Case
from sphimpact.cases.dam_break_2d import (build_free_surface_tank, check_free_surface_phase,
                                          check_lattice)
from sphimpact.config.specs import LENGTH, err

GEOMETRY = ("tank_length", "tank_height", "water_depth")


class TankAtRest2D(Case):
    kind = "tank_at_rest_2d"
    dim = 2
    fixed_phases = ("liquid",)
    specs = {f"geometry.{k}": LENGTH for k in GEOMETRY}

    def check(self, data):
        geo, num = data["geometry"], data["numerics"]
        check_free_surface_phase(self.kind, data)
        if geo["water_depth"] >= geo["tank_height"]:
            raise err("geometry.water_depth", f"must be below geometry.tank_height = "
                                              f"{geo['tank_height']!r} m (got {geo['water_depth']!r})")
        lengths = {"geometry.tank_length": geo["tank_length"],
                   "geometry.water_depth": geo["water_depth"]}
        check_lattice(num["dx"], lengths)
        return list(lengths.items())

    def wall_names(self, data):
        return ["left", "right", "floor", "roof"]

    def particle_count(self, data):
        geo, dx = data["geometry"], data["numerics"]["dx"]
        return self.count(geo["tank_length"], dx) * self.count(geo["water_depth"], dx)

    def build(self, scene):
        g = scene.data["geometry"]
        L = g["tank_length"]
        return build_free_surface_tank(scene, L, g["water_depth"], L, g["tank_height"],
                                       [("floor_centre", (0.5 * L, 0.0), (0.0, 1.0))])

    def summary(self, ds, scene):
        """Largest speed at the end over sqrt(g depth), the floor pressure's
        departure from rho g depth, the free surface's spread (highest minus
        lowest top particle of the columns, in dx)."""
        import numpy as np
        g = scene.get("scene.gravity")
        d = scene.get("geometry.water_depth")
        rho = scene.data["phases"]["liquid"]["rho0"]
        out = {}
        if "u" in ds:
            speed = np.hypot(ds["u"].values[-1], ds["v"].values[-1])
            out["speed_max_end"] = float(speed.max() / np.sqrt(g * d)) if g > 0 else float("nan")
        p = ds["probe_pressure"].values[0]
        if g > 0:
            out["floor_pressure_error"] = float(p[-1] / (rho * g * d) - 1.0)
        return out


CASE = TankAtRest2D()
