"""2D dam break against an elastic obstacle (Walhorn et al. 2005; docs/METHOD.md
§8.8): a water column ``column_width`` x ``column_height`` at the left wall of
a closed tank ``tank_length`` x ``tank_height`` collapses under gravity; its
surge hits an elastic obstacle clamped on the floor, its left face at
``geometry.obstacle_x``, ``geometry.obstacle_height`` high and
``structure.thickness`` wide (E = ``structure.youngs_modulus``, rho_s =
``structure.density``, nu = 0), and bends it. Liquid only (gauge pressures, as
the dam break's, cases/dam_break_2d.py).

The obstacle is a co-rotational beam on its centreline (``structure.elements``
elements, physics/beam.py), its section filled with boundary particles
(physics/structure.py), extended 2 h below the floor (rigid with the clamped
root, so that the fluid at the root sees a full kernel support). The recorded
point (columns structure_dx, structure_dy) is the obstacle's top-left corner,
the point of the published curves (validation/elastic_obstacle_2d/).
"""
from __future__ import annotations

from sphimpact.cases.base import Case
from sphimpact.cases.dam_break_2d import build_free_surface_tank, check_free_surface_phase, \
    check_lattice
from sphimpact.config.specs import LENGTH, err

GEOMETRY = ("column_width", "column_height", "tank_length", "tank_height", "obstacle_x",
            "obstacle_height")


class ElasticObstacle2D(Case):
    kind = "elastic_obstacle_2d"
    dim = 2
    fixed_phases = ("liquid",)
    has_structure = True
    specs = {f"geometry.{k}": LENGTH for k in GEOMETRY}
    report_sections = (
        ("Elastic obstacle: tip displacement against the published results",
         "sphimpact.report.elastic_obstacle:section_elastic_obstacle"),
        ("Conservation and energy", "sphimpact.report.health:section_health"),
    )

    def check(self, data):
        geo, num = data["geometry"], data["numerics"]
        check_free_surface_phase(self.kind, data)
        w, H = geo["column_width"], geo["column_height"]
        L, T = geo["tank_length"], geo["tank_height"]
        x0, hb = geo["obstacle_x"], geo["obstacle_height"]
        tb = data.get("structure", {}).get("thickness", 0.012)
        if not w < x0 < L - tb:
            raise err("geometry.obstacle_x", f"must lie between the column (width {w!r} m) and "
                                             f"the far wall at {L!r} m minus the obstacle's "
                                             f"thickness {tb!r} m (got {x0!r})")
        if not 0 < hb < T:
            raise err("geometry.obstacle_height", f"must be between 0 and tank_height = {T!r} m "
                                                  f"(got {hb!r})")
        if H >= T:
            raise err("geometry.column_height", f"must be below geometry.tank_height = {T!r} m "
                                                f"(got {H!r})")
        if tb < 2.0 * num["dx"]:
            raise err("numerics.dx", f"must be at most half the obstacle's thickness "
                                     f"{tb!r} m (two boundary particles across it; got "
                                     f"{num['dx']!r})")
        lengths = {"geometry.column_width": w, "geometry.column_height": H}
        check_lattice(num["dx"], lengths)
        return list(lengths.items()) + [("geometry.obstacle_height", hb)]

    def wall_names(self, data):
        return ["left", "right", "floor", "roof"]

    def particle_count(self, data):
        geo, dx = data["geometry"], data["numerics"]["dx"]
        return self.count(geo["column_width"], dx) * self.count(geo["column_height"], dx)

    def build(self, scene):
        from sphimpact.physics.beam import cantilever
        from sphimpact.physics.effects import key_value
        g = scene.data["geometry"]
        L = g["tank_length"]
        setup = build_free_surface_tank(
            scene, g["column_width"], g["column_height"], L, g["tank_height"],
            [("far_wall", (L, 0.5 * g["obstacle_height"]), (-1.0, 0.0)),
             ("floor_left", (0.0, 0.0), (0.0, 1.0))])
        tb = float(key_value(scene, "structure.thickness"))
        n_el = int(key_value(scene, "structure.elements"))
        beam = cantilever(g["obstacle_height"], n_el, float(key_value(scene,
                                                                      "structure.youngs_modulus")),
                          tb, float(key_value(scene, "structure.density")),
                          root=(g["obstacle_x"] + 0.5 * tb, 0.0))
        dx = scene.data["numerics"]["dx"]
        below = 2.0 * scene.data["numerics"]["eta"] * dx      # one kernel support
        # the top-left corner: the last node, offset along the section's
        # normal n = (-sin phi, cos phi) = (-1, 0) upright by +t/2 (upstream)
        setup.structure = {"beam": beam, "width": tb, "below": below,
                           "marker": (n_el, 0.0, 0.5 * tb)}
        return setup

    # ------------------------------------------------------------ analysis
    #: The published tip displacements (validation/elastic_obstacle_2d/):
    #: time (s), horizontal displacement of the top-left corner (m).
    TIP_DATA = ("meduri_2017", "ryzhakov_2010")

    def tip_comparison(self, t, dx_tip):
        """The SPH tip displacement against each published curve: per source
        its peak (value, time) and the SPH's, and the RMS difference over the
        common time range, relative to the source's peak."""
        import numpy as np

        from sphimpact.validation import published
        out = {}
        t = np.asarray(t, float)
        dx_tip = np.asarray(dx_tip, float)
        for name in self.TIP_DATA:
            d = published(self.kind, name)
            inside = (d["t"] >= t[0]) & (d["t"] <= t[-1])
            if inside.sum() < 2:
                continue
            ts = d["t"][inside]
            sph = np.interp(ts, t, dx_tip)
            k = int(np.argmax(d["dx"]))
            out[name] = {"peak": float(d["dx"][k]), "peak_time": float(d["t"][k]),
                         "rms": float(np.sqrt(np.mean((sph - d["dx"][inside]) ** 2))
                                      / d["dx"][k])}
        return out

    def summary(self, ds, scene):
        """The tip's first peak (value, time), its value at 0.4 s, the RMS
        difference to each published curve relative to its peak, the energy
        balance of the structure (work of the fluid - its energy, relative to
        the peak work)."""
        import numpy as np
        out = {}
        if "structure_dx" not in ds:
            return out
        t = ds["time"].values
        dxt = ds["structure_dx"].values
        k = int(np.nanargmax(dxt))
        out["tip_peak"] = float(dxt[k])
        out["tip_peak_time"] = float(t[k])
        if t[-1] >= 0.4:
            out["tip_at_0.4"] = float(np.interp(0.4, t, dxt))
        for name, m in self.tip_comparison(t, dxt).items():
            out[f"{name}_peak"] = m["peak"]
            out[f"{name}_peak_time"] = m["peak_time"]
            out[f"{name}_rms"] = m["rms"]
        work = ds["structure_work"].values
        energy = ds["structure_kinetic"].values + ds["structure_strain"].values
        wmax = float(np.nanmax(np.abs(work)))
        if wmax > 0:
            out["structure_energy_balance"] = float(np.nanmax(np.abs(work - energy)) / wmax)
        return out


CASE = ElasticObstacle2D()
