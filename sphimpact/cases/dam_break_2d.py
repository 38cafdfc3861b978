"""2D dam break, liquid only (docs/METHOD.md §8.7): a water column of width
``geometry.column_width`` and height ``geometry.column_height`` against the
left wall of a closed tank (``tank_length`` x ``tank_height``), at rest in
hydrostatic equilibrium at t = 0, collapses under gravity; its surge runs
along the floor and hits the far wall. No gas: the free surface is at the
ambient pressure, and pressures are gauge (the liquid's p_ref = 0).

Defaults: H = 0.3 m, column 2H wide, tank 5.366 H long (the geometry of
Colagrossi & Landrini 2003 and of Buchner's 2002 pressure measurements, probe
on the far wall 0.2 H above the floor). The column of width a and height 2a of
Martin & Moyce (1952) and Koshizuka & Oka (1996) is ``campaigns/dam_break.toml``'s
second case. Published data: ``sphimpact/validation/dam_break_2d/``.

x horizontal from the left wall, y up. Probes: far-wall pressure at
``geometry.probe_height``, floor pressure at the left wall's foot.
"""
from __future__ import annotations

import math

from sphimpact.cases.base import Case
from sphimpact.config.specs import LENGTH, err

GEOMETRY = ("column_width", "column_height", "tank_length", "tank_height", "probe_height")


def build_free_surface_tank(scene, width, height, length, tank_height, probes):
    """The Setup of a liquid-only tank: a hydrostatic water block [0, width] x
    [0, height] on a dx lattice in the closed tank [0, length] x [0,
    tank_height], walls left, right, floor, roof; ``probes``: (name, point,
    inward normal) on the walls. Pressures are gauge: p = rho g (height - y)
    with the EOS's p_ref = 0 at the free surface."""
    import numpy as np

    from sphimpact.cases.setup import Probe, Setup, builder_inputs, densities, lattice, pack_state
    _, dx, grav, _, table = builder_inputs(scene)
    x = lattice((0.0, 0.0), (width, height), dx)
    phase = np.zeros(x.shape[1], np.int64)
    p = _hydrostatic(x[1], height, table, grav)
    rho = densities(table, phase, p)
    omega = np.full(x.shape[1], dx * dx)
    e0, e1 = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    zero = np.zeros(2)
    walls = np.array([[[0.0, 0.0], e0, zero],             # left
                      [[length, 0.0], -e0, zero],         # right (the far wall)
                      [[0.0, 0.0], e1, zero],             # floor
                      [[0.0, tank_height], -e1, zero]])   # roof
    return Setup(pack_state(x, omega, rho * omega, np.zeros_like(x)), phase, table,
                 list(scene.phases), walls,
                 [Probe(n, np.asarray(pt, float), np.asarray(nv, float)) for n, pt, nv in probes],
                 np.array([0.0, 0.0]), np.array([length, tank_height]), 0.0, float("nan"),
                 wall_names=["left", "right", "floor", "roof"], fills_domain=False)


def _hydrostatic(y, height, table, grav):
    """Gauge pressure of the liquid at rest under a free surface at ``height``:
    dp/dy = -rho(p) g from p = 0 there (cases/setup.hydrostatic_pressure)."""
    import numpy as np

    from sphimpact.cases.setup import hydrostatic_pressure
    if grav <= 0:
        return np.zeros_like(y)
    return hydrostatic_pressure(y, np.zeros(y.shape[0], np.int64), table, grav, height, 0.0)


def check_free_surface_phase(kind, data):
    """A liquid-only scene: one Tait phase with its rest pressure p_ref = 0
    (gauge pressures, zero at the free surface: the pair fluxes push a surface
    particle outward with its own pressure, docs/METHOD.md §3.8)."""
    ph = data["phases"]["liquid"]
    if ph["eos"] != "tait":
        raise err("phases.liquid.eos", f'{kind} is liquid-only: set eos = "tait"')
    if ph.get("p_ref", 0.0) != 0.0:
        raise err("phases.liquid.p_ref", f"{kind} works in gauge pressure (0 at the free "
                                         f"surface): set p_ref = 0 (got {ph['p_ref']!r})")


def check_lattice(dx, lengths):
    """dx must divide each length of the water block (particles on one lattice)."""
    for name, length in lengths.items():
        n = round(length / dx)
        if abs(n * dx - length) > 1e-9 * length:
            raise err("numerics.dx", f"must divide the water block's lengths ({name} = "
                                     f"{length:.6g} m is not a multiple of {dx!r} m)")


class DamBreak2D(Case):
    kind = "dam_break_2d"
    dim = 2
    fixed_phases = ("liquid",)
    specs = {f"geometry.{k}": LENGTH for k in GEOMETRY}
    report_sections = (
        ("Surge front and far-wall pressure against the experiments",
         "sphimpact.report.dam_break:section_dam_break"),
    )

    def check(self, data):
        geo, num = data["geometry"], data["numerics"]
        check_free_surface_phase(self.kind, data)
        w, H = geo["column_width"], geo["column_height"]
        L, T = geo["tank_length"], geo["tank_height"]
        if w >= L:
            raise err("geometry.column_width", f"must be smaller than geometry.tank_length = "
                                               f"{L!r} m (got {w!r}): the column needs room to fall")
        if H >= T:
            raise err("geometry.column_height", f"must be below geometry.tank_height = {T!r} m "
                                                f"(got {H!r})")
        if not 0.0 < geo["probe_height"] < T:
            raise err("geometry.probe_height", f"must lie on the far wall, between 0 and "
                                               f"tank_height = {T!r} m (got {geo['probe_height']!r})")
        lengths = {"geometry.column_width": w, "geometry.column_height": H}
        check_lattice(num["dx"], lengths)
        return list(lengths.items())

    def wall_names(self, data):
        return ["left", "right", "floor", "roof"]

    def particle_count(self, data):
        geo, dx = data["geometry"], data["numerics"]["dx"]
        return self.count(geo["column_width"], dx) * self.count(geo["column_height"], dx)

    def build(self, scene):
        g = scene.data["geometry"]
        L = g["tank_length"]
        return build_free_surface_tank(
            scene, g["column_width"], g["column_height"], L, g["tank_height"],
            [("far_wall", (L, g["probe_height"]), (-1.0, 0.0)),
             ("floor_left", (0.0, 0.0), (0.0, 1.0))])

    # ------------------------------------------------------------ analysis
    @staticmethod
    def surge_front(x, y, dx, floor_layer=4):
        """x of the surge front in each snapshot: the largest x of the
        particles within ``floor_layer`` spacings of the floor (the toe; a
        drop thrown ahead above it is not the front). x, y: (n_snap, n)."""
        import numpy as np
        low = y < floor_layer * dx
        return np.where(low.any(axis=1), np.where(low, x, -np.inf).max(axis=1), np.nan)

    #: The published surge fronts of a column of width a and height 2a: Z = x/a
    #: against T = t sqrt(2 g / a) (validation/dam_break_2d/).
    FRONT_DATA = ("martin_moyce_1952", "martin_moyce_1952_small", "koshizuka_oka_1996")

    @staticmethod
    def is_martin_moyce(scene) -> bool:
        """The column of the published fronts: height = 2 x width."""
        return abs(scene.get("geometry.column_height") / scene.get("geometry.column_width")
                   - 2.0) < 1e-9

    def front_comparison(self, scene, tsnap, front):
        """The SPH front against the published ones (only for a column of
        height 2a): a table at each data point of Martin & Moyce's a = 2.25 in
        set (T, Z of each source interpolated where it has data, the band
        [min, max] of the sources, the SPH Z and its relative difference to
        the 2.25 in set), or None for another column."""
        import numpy as np
        import pandas as pd

        from sphimpact.validation import published
        if not self.is_martin_moyce(scene):
            return None
        a = scene.get("geometry.column_width")
        g = scene.get("scene.gravity")
        T_sph = np.asarray(tsnap) * np.sqrt(2.0 * g / a)
        Z_sph = np.asarray(front) / a
        data = {n: published(self.kind, n) for n in self.FRONT_DATA}
        ref = data["martin_moyce_1952"]
        T = ref["T"][ref["T"] <= T_sph[-1]]
        out = pd.DataFrame({"T": T})
        for n, d in data.items():
            inside = (T >= d["T"][0]) & (T <= d["T"][-1])
            out[n] = np.where(inside, np.interp(T, d["T"], d["Z"]), np.nan)
        cols = list(self.FRONT_DATA)
        out["band_min"] = out[cols].min(axis=1)
        out["band_max"] = out[cols].max(axis=1)
        out["sph"] = np.interp(T, T_sph, Z_sph)
        out["error"] = out["sph"] / out["martin_moyce_1952"] - 1.0
        mps = published(self.kind, "koshizuka_oka_1996_mps")
        out["mps"] = np.where(T <= mps["T"][-1], np.interp(T, mps["T"], mps["Z"]), np.nan)
        out["in_band"] = (out["sph"] >= out["band_min"] * (1 - 1e-12)) & (
            out["sph"] <= out["band_max"] * (1 + 1e-12))
        return out

    #: TrixiParticles.jl's computed dam break of the column H high and 2H wide
    #: (validation/dam_break_2d/trixiparticles_*.csv): its front until it reaches
    #: the far wall and its far-wall pressure at two heights (y/H of De Courcy et
    #: al.'s sensors P3 and P4), WCSPH at H/dx = 400 the reference, WCSPH at 80
    #: and EDAC at 400 its spread.
    SPH_REF = "trixiparticles"
    SPH_REF_SENSORS = {"P3": 0.1, "P4": 0.8 / 3.0}
    SPH_REF_FRONT_T = (0.5, 2.2)     # T range of the front comparison (before the wall)

    @staticmethod
    def is_colagrossi(scene) -> bool:
        """The column of Buchner's probe and of the TrixiParticles reference:
        width = 2 x height, tank 5.366 H."""
        H = scene.get("geometry.column_height")
        return (abs(scene.get("geometry.column_width") / H - 2.0) < 1e-9
                and abs(scene.get("geometry.tank_length") / H - 5.366) < 1e-3)

    def sph_ref_sensor(self, scene):
        """The TrixiParticles sensor at this run's probe height (within 0.5 % of
        H) for the column H high and 2H wide, or None."""
        if not self.is_colagrossi(scene):
            return None
        y = scene.get("geometry.probe_height") / scene.get("geometry.column_height")
        for name, ys in self.SPH_REF_SENSORS.items():
            if abs(y - ys) < 0.005:
                return name
        return None

    def sph_ref_comparison(self, scene, tsnap, front, t, p):
        """For the column H high and 2H wide: the front (x/H) against
        TrixiParticles' WCSPH at H/dx = 400 over SPH_REF_FRONT_T (largest and
        mean relative difference, and the spread of its two other runs there),
        and, where the probe sits at one of its sensors, the mean far-wall
        pressure over the plateau against its three runs'. {} otherwise."""
        import numpy as np

        from sphimpact.validation import published
        if not self.is_colagrossi(scene):
            return {}
        H = scene.get("geometry.column_height")
        g = scene.get("scene.gravity")
        rho = scene.data["phases"]["liquid"]["rho0"]
        ts = np.sqrt(g / H)
        ref = published(self.kind, self.SPH_REF + "_front")
        lo, hi = self.SPH_REF_FRONT_T
        T = ref["T"][(ref["T"] >= lo) & (ref["T"] <= min(hi, tsnap[-1] * ts))]
        out = {}
        if len(T):
            z = np.interp(T, np.asarray(tsnap) * ts, np.asarray(front) / H)
            z400 = np.interp(T, ref["T"], ref["Z_wcsph_400"])
            err = z / z400 - 1.0
            out["front_vs_sph_ref_max"] = float(err[np.argmax(np.abs(err))])
            out["front_vs_sph_ref_mean"] = float(err.mean())
            spread = np.maximum(np.abs(np.interp(T, ref["T"], ref["Z_wcsph_80"]) / z400 - 1),
                                np.abs(np.interp(T, ref["T"], ref["Z_edac_400"]) / z400 - 1))
            out["sph_ref_front_spread"] = float(spread.max())
        sensor = self.sph_ref_sensor(scene)
        if sensor is not None and t[-1] * ts >= self.PLATEAU[1]:
            wall = published(self.kind, self.SPH_REF + "_wall")
            out["sph_ref_sensor"] = sensor
            # the reference clips negative pressures to 0 (its sensor); the same here
            out["wall_plateau_at_sensor"] = self._rise_and_plateau(
                np.asarray(t) * ts, np.clip(np.asarray(p) / (rho * g * H), 0.0, None))[1]
            for run in ("wcsph_400", "wcsph_80", "edac_400"):
                out[f"sph_ref_plateau_{run}"] = self._rise_and_plateau(
                    wall["T"], wall[f"{sensor}_{run}"])[1]
        return out

    def summary(self, ds, scene):
        """Dam-break metrics (SI and dimensionless with H = column height):
        the time the front reaches the far wall (t sqrt(g/H)), the front
        position at t sqrt(g/H) = 1, 2 (x/H), the far-wall pressure's first
        peak (p / rho g H) and its time; for the column H high and 2H wide the
        comparison with TrixiParticles' computation (sph_ref_comparison)."""
        import numpy as np
        H = scene.get("geometry.column_height")
        g = scene.get("scene.gravity")
        rho = scene.data["phases"]["liquid"]["rho0"]
        dx = scene.get("numerics.dx")
        L = scene.get("geometry.tank_length")
        out = {}
        if g <= 0:
            return out
        ts = np.sqrt(g / H)
        if "x" in ds:
            tsnap = ds["snapshot_time"].values
            front = self.surge_front(ds["x"].values, ds["y"].values, dx)
            for tt in (1.0, 2.0):
                if tsnap[-1] * ts >= tt:
                    out[f"front_at_{int(tt)}"] = float(np.interp(tt / ts, tsnap, front) / H)
            hit = np.flatnonzero(front >= L - 2.0 * dx)
            out["front_arrival"] = float(tsnap[hit[0]] * ts) if hit.size else math.nan
            cmp = self.front_comparison(scene, tsnap, front)
            if cmp is not None and len(cmp):
                out["front_error_max"] = float(cmp["error"].abs().max())
                out["front_error_mean"] = float(cmp["error"].mean())
                out["front_in_band"] = int(cmp["in_band"].sum())
                out["front_points"] = int(len(cmp))
            if cmp is not None and len(cmp):
                above = (cmp["sph"] / cmp["band_max"] - 1.0).clip(lower=0.0)
                below = (1.0 - cmp["sph"] / cmp["band_min"]).clip(lower=0.0)
                out["front_band_excess"] = float(np.maximum(above, below).max())
                m = cmp["mps"].notna()
                if m.any():
                    out["front_vs_mps_max"] = float((cmp["sph"][m] / cmp["mps"][m] - 1).abs().max())
        p = ds["probe_pressure"].values[0]
        t = ds["time"].values
        if np.any(np.isfinite(p)):          # (NaN while no particle is near the probe)
            k = int(np.nanargmax(p))
            out["wall_peak"] = float(p[k] / (rho * g * H))
            out["wall_peak_time"] = float(t[k] * ts)
            out.update(self.wall_pressure_metrics(t * ts, p / (rho * g * H)))
        if "x" in ds:
            out.update(self.sph_ref_comparison(scene, tsnap, front, t, p))
        return out

    #: Windows of the far-wall pressure (T = t sqrt(g/H)): the rise (first
    #: T above WALL_RISE x rho g H) and the mean over the plateau after the
    #: impact, before the plunging run-up returns.
    WALL_RISE = 0.3
    PLATEAU = (3.0, 5.5)

    def wall_pressure_metrics(self, T, P):
        """(rise time, plateau mean) of a far-wall trace P = p/(rho g H) against
        T = t sqrt(g/H), and Buchner's (2002) the same way."""
        import numpy as np

        from sphimpact.validation import published
        d = published(self.kind, "buchner_2002")
        order = np.argsort(d["T"])
        rise, plateau = self._rise_and_plateau(T, P)
        b_rise, b_plateau = self._rise_and_plateau(d["T"][order], d["P"][order])
        return {"wall_rise": rise, "wall_plateau": plateau,
                "buchner_wall_rise": b_rise, "buchner_wall_plateau": b_plateau}

    def _rise_and_plateau(self, T, P):
        """The first T with P above WALL_RISE and the mean P over PLATEAU (NaN
        where the trace does not reach it)."""
        import numpy as np
        P = np.asarray(P, dtype=float)
        up = np.flatnonzero(np.nan_to_num(P, nan=-np.inf) > self.WALL_RISE)
        win = (T >= self.PLATEAU[0]) & (T <= self.PLATEAU[1]) & np.isfinite(P)
        return (float(T[up[0]]) if up.size else math.nan,
                float(np.mean(P[win])) if T[-1] >= self.PLATEAU[1] else math.nan)


CASE = DamBreak2D()
