"""2D breaking-wave impact on a wall with an entrapped gas pocket
(docs/METHOD.md §8.6), started just before impact as in Guilcher et al.
(ISOPE 2010): a closed tank ``geometry.length`` x ``height`` full of gas, the
impacted wall at x = length; a trough layer of liquid (``trough_depth``) at
rest along the floor; a wave body from the floor to ``crest_top``, of
horizontal extent ``body_length``, its front face ``face_gap`` from the wall,
carrying an overhanging crest of length ``overhang`` between
``crest_bottom`` and ``crest_top``.

Initial state (the choice the issue asks to document, §8.6):

* velocity: u = U s(y), v = 0 in the liquid, s the smooth step
  3 e^2 - 2 e^3 of e = (y - trough_depth)/(crest_bottom - trough_depth)
  clipped to [0, 1]: the crest and the body above its underside move at U =
  ``wave.speed``, the trough (and the body below its surface) is at rest,
  and the field is continuous (C1) inside the liquid, so that no pair of
  neighbouring liquid particles starts a water hammer rho c dU. A parallel
  shear flow is divergence-free and an exact steady Euler flow away from its
  free surfaces; the gas is at rest;
* pressure: the gas at p0; the liquid at the incompressible pressure of that
  state (cases/setup.incompressible_pressure: Laplace's equation, p = p0 on
  the free surfaces, hydrostatic gradient on the floor), so that it starts
  without a pressure jump inside the liquid (e.g. between the 5 m body and
  the 2 m trough next to it).

The trapped gas: between steps (``monitor``) the gas particles are linked
when closer than 1.5 mean spacings (a liquid film of one particle separates
them); the gas component under the crest next to the wall is the pocket once
it no longer links to the gas at the far end of the roof. At that moment its
particles are relabelled to the phase ``pocket`` (the same gas: a marker),
whose volume and mean pressure the engine records every step:
``pocket_area(time)`` and ``pocket_pressure(time)``, NaN before closure.
The crest-tip arrival time is when the foremost liquid particle above the
mid-height of the pocket comes within 1.5 of its spacings of the wall: one
layer of gas particles is left between them, a film the particles cannot
expel (the crest then slows from U to ~U/8 in the coarse test); linearly
interpolated between the checks.

Outputs: ``wall_pressure(gauge, time)`` (Shepard probes on the wall, with
``gauge_height``), ``pocket_pressure``, ``pocket_area``, the run attributes
``crest_arrival_time`` and ``pocket_closure_time``, the void diagnostics,
snapshots. Reference: the Bagnold-type pocket model of
sphimpact/wave_theory.py, started from the measured pocket at closure.
"""
from __future__ import annotations

import math

from sphimpact.cases.base import Case, void_summary
from sphimpact.config.specs import LENGTH, Num, err, positive

GEOMETRY = ("length", "height", "trough_depth", "crest_top", "body_length", "face_gap",
            "overhang", "crest_bottom")
#: Checks of the pocket (closure, crest tip) every this many seconds of
#: simulated time at full scale (times sqrt(scene.scale) at model scale, so
#: that a Froude-scaled run checks at the same instants), from the start
#: until the pocket has closed.
CHECK_EVERY = 2.5e-4
#: The crest tip has arrived when its foremost particle's centre is this many
#: of its spacings from the wall (one gas particle left between).
ARRIVAL = 1.5
#: The pocket's area rate at closure: a linear fit over this many seconds
#: (full scale; times sqrt(scene.scale) at model scale).
CLOSURE_FIT = 2.0e-3
#: Gas particles closer than this many mean spacings (sqrt of their volumes) are linked.
LINK = 1.5


def _model_seconds(scene, t_fs: float) -> float:
    """A full-scale duration in the scene's own (Froude-scaled) time."""
    return t_fs * math.sqrt(scene.get("scene.scale"))


class WaveImpact2D(Case):
    kind = "wave_impact_2d"
    dim = 2
    fixed_phases = ("gas", "liquid")
    specs = {**{f"geometry.{k}": LENGTH for k in GEOMETRY},
             "wave.speed": positive("speed", "m/s"),
             "gauges.bottom": Num("m", lambda v: v >= 0, "must be a height >= 0 m"),
             "gauges.top": LENGTH,
             "gauges.count": Num("", lambda v: v >= 1 and v == int(v),
                                 "must be a whole number >= 1")}
    scaled_keys = {"wave.speed": "velocity", "gauges.bottom": "length", "gauges.top": "length"}
    impact_height = None
    report_sections = (
        ("Pocket and wall pressure at full scale (as paper Fig. 10 for the patch)",
         "sphimpact.report.wave_impact:section_traces"),
        ("Froude scaling: model scale against scale 1",
         "sphimpact.report.wave_impact:section_scaling"),
        ("Wall pressure maxima along the height", "sphimpact.report.wave_impact:section_wall"),
        ("Resolution", "sphimpact.report.wave_impact:section_resolution"),
        ("Pressure and velocity fields (paper Figs 8 and 13)",
         "sphimpact.report.wave_impact:section_fields"),
        ("Rigid wall against an elastic wall panel (hydro-elasticity)",
         "sphimpact.report.wave_panel:section_panel"),
        ("Void diagnostics", "sphimpact.report.gas_pocket:section_void"),
        ("Conservation and energy", "sphimpact.report.health:section_health"),
    )
    marker_phases = {"pocket": "gas"}     # the entrapped gas, relabelled at closure

    # ------------------------------------------------------------ scene
    def check(self, data):
        g, dx = data["geometry"], data["numerics"]["dx"]
        order = [("geometry.trough_depth", g["trough_depth"]),
                 ("geometry.crest_bottom", g["crest_bottom"]),
                 ("geometry.crest_top", g["crest_top"]), ("geometry.height", g["height"])]
        for (na, a), (nb, b) in zip(order, order[1:]):
            if not a < b:
                raise err(na, f"must be below {nb} = {b!r} m (got {a!r}): trough < crest "
                              "underside < crest top < tank height")
        if not g["overhang"] < g["face_gap"]:
            raise err("geometry.overhang", f"must be shorter than geometry.face_gap = "
                                           f"{g['face_gap']!r} m (got {g['overhang']!r}): the "
                                           "crest tip starts off the wall")
        if not g["face_gap"] + g["body_length"] < g["length"]:
            raise err("geometry.body_length", f"body_length + face_gap must be below "
                                              f"geometry.length = {g['length']!r} m")
        for name in ("length", "height"):
            n = round(g[name] / dx)
            if abs(n * dx - g[name]) > 1e-9 * g[name]:
                raise err("numerics.dx", f"must divide geometry.{name} = {g[name]:.6g} m "
                                         f"(the particles sit on one lattice; got {dx!r} m)")
        gb, gt = data["gauges"]["bottom"], data["gauges"]["top"]
        if not gb < gt <= g["height"]:
            raise err("gauges.top", f"must lie above gauges.bottom = {gb!r} m and at most "
                                    f"geometry.height = {g['height']!r} m (got {gt!r})")
        return [("geometry.trough_depth", g["trough_depth"]),
                ("geometry.crest_bottom - geometry.trough_depth",
                 g["crest_bottom"] - g["trough_depth"]),
                ("geometry.crest_top - geometry.crest_bottom", g["crest_top"] - g["crest_bottom"]),
                ("geometry.overhang", g["overhang"]),
                ("geometry.face_gap - geometry.overhang", g["face_gap"] - g["overhang"]),
                ("geometry.body_length", g["body_length"])]

    def wall_names(self, data):
        return ["left", "wall", "floor", "roof"]

    def describe(self, data):
        g, U = data["geometry"], data["wave"]["speed"]
        gap = g["face_gap"] - g["overhang"]
        return [f"crest tip {gap:g} m from the wall: arrival after ~{1e3 * gap / U:.3g} ms"]

    def particle_count(self, data):
        g, dx = data["geometry"], data["numerics"]["dx"]
        return self.count(g["length"], dx) * self.count(g["height"], dx)

    # ------------------------------------------------------------ setup
    def build(self, scene):
        import numpy as np

        from sphimpact.cases.setup import (Probe, Setup, builder_inputs, densities,
                                           incompressible_pressure, lattice, pack_state)
        from sphimpact.physics.eos import PREF
        g, dx, grav, phases, table = builder_inputs(scene)
        ig, il = scene.phases.index("gas"), scene.phases.index("liquid")
        # the pocket phase: the same gas, a marker set at closure (monitor)
        table = np.vstack((table, table[ig]))
        names = list(scene.phases) + ["pocket"]
        L, H = g["length"], g["height"]
        nx, ny = int(round(L / dx)), int(round(H / dx))
        x = lattice((0.0, 0.0), (L, H), dx)
        liquid = self.liquid_mask(scene.data, x[0], x[1])
        phase = np.where(liquid, il, ig).astype(np.int64)
        u = np.zeros_like(x)
        u[0] = np.where(liquid, self.velocity_profile(scene.data, x[1]), 0.0)
        p0 = table[ig, PREF]    # gas p0 = K
        p = np.full(x.shape[1], p0)
        pl = incompressible_pressure(liquid.reshape(nx, ny), dx, phases[il]["rho0"], grav, p0)
        p[liquid] = pl.ravel()[liquid]
        rho = densities(table, phase, p)
        omega = np.full(x.shape[1], dx * dx)
        e0, e1, zero = np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.zeros(2)
        walls = np.array([[[0.0, 0.0], e0, zero], [[L, 0.0], -e0, zero],
                          [[0.0, 0.0], e1, zero], [[0.0, H], -e1, zero]])
        probes = [Probe(f"gauge_{k:02d}", np.array([L, z]), -e0)
                  for k, z in enumerate(self.gauge_heights(scene.data))]
        return Setup(pack_state(x, omega, rho * omega, u), phase, table, names, walls, probes,
                     np.array([0.0, 0.0]), np.array([L, H]), p0, float("nan"),
                     wall_names=self.wall_names(scene.data))

    @staticmethod
    def liquid_mask(data, x, y):
        """Whether the points (x, y) lie in the initial liquid: trough, body, crest."""
        g = data["geometry"]
        face = g["length"] - g["face_gap"]
        body = (x > face - g["body_length"]) & (x < face) & (y < g["crest_top"])
        crest = ((x >= face) & (x < face + g["overhang"]) & (y > g["crest_bottom"])
                 & (y < g["crest_top"]))
        return (y < g["trough_depth"]) | body | crest

    @staticmethod
    def velocity_profile(data, y):
        """u(y) = U s(e), s = 3 e^2 - 2 e^3, e from 0 at the trough's surface to
        1 at the crest's underside (module docstring)."""
        import numpy as np
        g = data["geometry"]
        e = np.clip((y - g["trough_depth"]) / (g["crest_bottom"] - g["trough_depth"]), 0.0, 1.0)
        return data["wave"]["speed"] * e * e * (3.0 - 2.0 * e)

    @staticmethod
    def gauge_heights(data):
        import numpy as np
        gg = data["gauges"]
        return np.linspace(gg["bottom"], gg["top"], int(gg["count"]))

    def monitor(self, scene, setup):
        return PocketMonitor(scene, setup)

    # ------------------------------------------------------------ outputs
    def outputs(self, scene, result) -> dict:
        """wall_pressure(gauge, time) with gauge_height; pocket_pressure(time)
        and pocket_area(time) from the pocket phase (NaN before closure)."""
        import numpy as np
        k = list(result.phase_names).index("pocket")
        with np.errstate(invalid="ignore"):
            area = np.where(result.phase_volume[k] > 0.0, result.phase_volume[k], np.nan)
        return {
            "wall_pressure": ("Pa", "absolute pressure at the wall gauges (Shepard probes on "
                                    "the impacted wall x = length)",
                              result.probe_pressure.copy(),
                              ("gauge", "gauge_height", "m", "height of the wall gauge",
                               self.gauge_heights(scene.data))),
            "pocket_pressure": ("Pa", "volume-weighted mean absolute pressure of the entrapped "
                                      "gas (NaN before closure)", result.phase_pressure[k].copy()),
            "pocket_area": ("m2", "area of the entrapped gas, sum of its particle volumes "
                                  "(NaN before closure)", area),
        }

    def summary(self, ds, scene, model=None):
        """Closure, the pocket's first compression and oscillation, the wall
        impulse and peak, the void diagnostics' extremes. ``model``: the
        run's reference_model if the caller has it already (else computed)."""
        import numpy as np
        from sphimpact.wave_theory import pocket_cycles, pocket_pulse, wall_impulse
        t = np.asarray(ds["time"].values, dtype=float)
        out = void_summary(ds)
        for key in ("crest_arrival_time", "pocket_closure_time"):
            if key in ds.attrs:
                out[key] = float(ds.attrs[key])
        if "wall_pressure" in ds:
            wp = np.asarray(ds["wall_pressure"].values, dtype=float)
            z = np.asarray(ds["gauge_height"].values, dtype=float)
            p0 = float(ds.attrs.get("p0", np.nan))
            out["wall_pressure_max"] = float(np.nanmax(wp))
            out["wall_pressure_min"] = float(np.nanmin(wp))
            out["wall_impulse"] = wall_impulse(t, z, wp, p0)
        if "panel_deflection_max" in ds:
            # [wall_panel] the deflection of largest magnitude and the impulse of
            # the net normal load on the panel, fluid minus back pressure (N s/m,
            # positive outward: the gauge load that bends it)
            w = np.asarray(ds["panel_deflection_max"].values, dtype=float)
            k = int(np.nanargmax(np.abs(w)))
            out["panel_w_max"] = float(w[k])
            out["panel_w_max_time"] = float(t[k])
            pn = scene.data["panel"]
            p_back = float(pn.get("back_pressure", ds.attrs.get("p0", 0.0)))
            net = -np.nan_to_num(np.asarray(ds["panel_force"].values, dtype=float)) - p_back * (
                pn["top"] - pn["bottom"])
            net[0] = 0.0                       # (the initial record has no force yet)
            out["panel_impulse"] = float(np.trapezoid(net, t))
        if "p" in ds and "phase" in ds:
            # tension: the lowest liquid pressure in the snapshots (absolute; a
            # liquid without a cavitation model can go below 0, docs/METHOD.md §8.6)
            names = [str(n) for n in ds["phase_name"].values]
            liq = np.asarray(ds["phase"].values) == names.index("liquid")
            out["liquid_p_min"] = float(np.nanmin(np.where(liq, ds["p"].values, np.inf)))
        if "pocket_pressure" in ds:
            pp = np.asarray(ds["pocket_pressure"].values, dtype=float)
            cyc = pocket_cycles(t, pp)
            out.update(cyc)
            # the pressure impulse of the pocket's first compression, and the wall's
            # impulse over that pulse (the first impact, apart from the later run-up)
            pulse = pocket_pulse(t, pp, float(ds.attrs.get("p0", np.nan)), cyc)
            out.update(pulse)
            if "pocket_area" in ds and pulse:
                # the pocket at its most compressed in that pulse: how much gas the
                # closing crest trapped, the measure that does not hinge on the
                # closure's instant (which moves with a particle's escape)
                area = np.asarray(ds["pocket_area"].values, dtype=float)
                inpulse = (t <= pulse["pocket_pulse_end"]) & np.isfinite(area)
                if inpulse.any():
                    out["pocket_area_min"] = float(area[inpulse].min())
            if "wall_pressure" in ds and pulse:
                out["wall_impulse_pulse"] = wall_impulse(t, z, wp, p0, cyc["pocket_closed_at"],
                                                         pulse["pocket_pulse_end"])
            ref = model if model is not None else self.reference_model(scene, ds)
            if ref is not None:
                from sphimpact.wave_theory import solve_pocket
                sol = solve_pocket(ref, max(float(t[-1]) - cyc["pocket_closed_at"], 1e-6))
                out.update(ref_effective_mass=ref.M, ref_p_max=sol.p_max,
                           ref_t_max=cyc["pocket_closed_at"] + sol.t_max, ref_period=sol.period)
                if "pocket_p_max" in cyc:
                    out["p_max_error"] = cyc["pocket_p_max"] / sol.p_max - 1.0
                if "pocket_period" in cyc and np.isfinite(sol.period):
                    out["first_period"] = cyc["pocket_first_period"]
                    out["period_error"] = cyc["pocket_first_period"] / sol.period - 1.0
        return out

    def reference_model(self, scene, ds):
        """The Bagnold-type pocket model (sphimpact/wave_theory.py) of a stored
        run, from the pocket measured at closure: its area, pressure and area
        rate (a linear fit over CLOSURE_FIT seconds), the effective mass of the
        liquid region in the first snapshot after closure (rasterised on
        cells of dx/2 by the nearest particle) and the hydrostatic head of the
        crest top above the pocket's centroid. None before closure."""
        import numpy as np
        from scipy.spatial import cKDTree

        from sphimpact.wave_theory import BagnoldPocket, added_mass
        t = np.asarray(ds["time"].values, dtype=float)
        pp = np.asarray(ds["pocket_pressure"].values, dtype=float)
        area = np.asarray(ds["pocket_area"].values, dtype=float)
        ok = np.flatnonzero(np.isfinite(pp) & np.isfinite(area))
        st = np.asarray(ds["snapshot_time"].values, dtype=float)
        if ok.size < 3:
            return None
        i0 = ok[0]
        after = np.flatnonzero(st >= t[i0])
        if after.size == 0:
            return None
        fit = ok[t[ok] <= t[i0] + _model_seconds(scene, CLOSURE_FIT)]
        dA = float(np.polyfit(t[fit], area[fit], 1)[0]) if fit.size > 1 else 0.0
        k = int(after[0])
        x, y = ds["x"].values[k], ds["y"].values[k]
        phase = ds["phase"].values[k].astype(int)
        names = [str(n) for n in ds["phase_name"].values]
        il, ipk = names.index("liquid"), names.index("pocket")
        g = scene.data["geometry"]
        dxg = 0.5 * scene.data["numerics"]["dx"]
        nx, ny = int(round(g["length"] / dxg)), int(round(g["height"] / dxg))
        X, Y = np.meshgrid((np.arange(nx) + 0.5) * dxg, (np.arange(ny) + 0.5) * dxg,
                           indexing="ij")
        nearest = cKDTree(np.c_[x, y]).query(np.c_[X.ravel(), Y.ravel()])[1]
        cell = phase[nearest].reshape(nx, ny)
        rho = scene.data["phases"]["liquid"]["rho0"]
        M = added_mass(cell == il, cell == ipk, dxg, rho)
        depth = g["crest_top"] - float(np.mean(y[phase == ipk]))
        gas = scene.data["phases"]["gas"]
        p_a = gas["rho0"] * gas["c0"] ** 2 / gas["gamma"]
        return BagnoldPocket(A_c=float(area[i0]), dA_c=dA, p_c=float(pp[i0]),
                             p_e=p_a + rho * scene.get("scene.gravity") * depth, M=M,
                             gamma=gas["gamma"])


class PocketMonitor:
    """Closure of the pocket and the crest-tip arrival (module docstring),
    checked every CHECK_EVERY seconds until both have happened."""

    def __init__(self, scene, setup):
        g = scene.data["geometry"]
        self.L, self.H = g["length"], g["height"]
        self.y_mid = 0.5 * (g["trough_depth"] + g["crest_bottom"])
        self.ig = scene.phases.index("gas")
        self.il = scene.phases.index("liquid")
        self.ipocket = list(setup.phase_names).index("pocket")
        self.dx = scene.data["numerics"]["dx"]
        self.every = _model_seconds(scene, CHECK_EVERY)
        self.closed_at = None
        self.arrival = None
        self.last = None            # (t, distance of the tip to the wall) at the last check
        self.n_pocket = 0

    def next_check(self, t):
        done = self.closed_at is not None and self.arrival is not None
        return math.inf if done else t + self.every

    def check(self, engine, y, t):
        import numpy as np
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components
        from scipy.spatial import cKDTree
        ids, x, omega, phase = engine.particles(y)
        if self.arrival is None:
            tip = np.flatnonzero((phase == self.il) & (x[1] > self.y_mid))
            if tip.size:
                k = tip[np.argmax(x[0, tip])]
                # arrived: the foremost particle's centre within 1.5 of its spacings
                # of the wall, one particle layer of gas left (which the particles
                # cannot expel: the last gas film is not resolved)
                gap = self.L - x[0, k] - ARRIVAL * math.sqrt(omega[k])
            else:
                gap = np.inf
            if gap <= 0.0:
                t0, g0 = self.last if self.last is not None else (t, gap)
                self.arrival = t0 + (t - t0) * g0 / (g0 - gap) if g0 > gap else t
            self.last = (t, gap)
        if self.closed_at is not None:
            return
        gas = np.flatnonzero(phase == self.ig)
        xs = x[:, gas].T
        # the pocket seed: the gas nearest the wall at mid-height under the crest;
        # the far gas: nearest the roof at the far end of the tank
        tree = cKDTree(xs)
        seed = tree.query([self.L, self.y_mid])[1]
        far = tree.query([0.0, self.H])[1]
        # linked: closer than LINK mean spacings of the two (the spacing follows the
        # gas' expansion in the jets through the closing gap)
        s = np.sqrt(omega[gas])
        pairs = tree.query_pairs(LINK * s.max(), output_type="ndarray")
        r = np.linalg.norm(xs[pairs[:, 0]] - xs[pairs[:, 1]], axis=1)
        pairs = pairs[r < 0.5 * LINK * (s[pairs[:, 0]] + s[pairs[:, 1]])]
        n = len(gas)
        graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        _, label = connected_components(graph, directed=False)
        if label[seed] != label[far]:
            members = gas[label == label[seed]]
            engine.set_phase(ids[members], self.ipocket)
            self.closed_at = t
            self.n_pocket = int(members.size)

    def attrs(self):
        out = {}
        if self.arrival is not None:
            out["crest_arrival_time"] = float(self.arrival)
        if self.closed_at is not None:
            out["pocket_closure_time"] = float(self.closed_at)
            out["pocket_particles"] = self.n_pocket
        return out


CASE = WaveImpact2D()
