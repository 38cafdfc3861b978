"""2D entrapped gas pocket (docs/METHOD.md §8.5 and §5.2): a cylindrical gas
pocket of radius ``geometry.pocket_radius`` centred in a liquid disc of
radius ``geometry.liquid_radius``, the rest of a closed square tank of side
``geometry.tank_size`` (centred on the pocket) filled with gas at p0; the
pocket starts at the uniform pressure ``pocket.pressure``, everything else
at p0 and at rest. The pocket expands, overshoots below p0 and recompresses:
the compression-expansion cycles whose expansion phase the paper's model
could not simulate without void cavities.

The pocket gas is a phase of its own (``phases.pocket``, by default the
tank's air), so that its volume and mean pressure are recorded every step
(``phase_volume``, ``phase_pressure``) and give ``pocket_pressure(time)``
and ``pocket_radius(time)`` (the full-disc equivalent radius sqrt(A/pi) of
the pocket's area A = sum of omega, times 4 for a quarter model).
``geometry.symmetry = "quarter"`` models the quadrant x, y >= 0 with symmetry
planes (slip walls) at x = 0 and y = 0; ``"none"`` the whole tank. The
reference is the 2D Rayleigh-Plesset model of sphimpact/pocket_theory.py,
started from the SPH's own initial pocket and liquid areas (the lattice
discretises the circles).
"""
from __future__ import annotations

import math

from sphimpact.cases.base import Case, void_summary
from sphimpact.config.specs import LENGTH, Choice, err, positive

GEOMETRY = ("pocket_radius", "liquid_radius", "tank_size")
#: Area factor of the model: a quarter model holds a quarter of every area.
AREA_FACTOR = {"quarter": 4.0, "none": 1.0}


class GasPocket2D(Case):
    kind = "gas_pocket_2d"
    dim = 2
    refinable = True
    fixed_phases = ("gas", "liquid", "pocket")
    specs = {**{f"geometry.{k}": LENGTH for k in GEOMETRY},
             "geometry.symmetry": Choice("symmetry", ("quarter", "none")),
             "pocket.pressure": positive("pressure", "Pa")}
    scaled_keys = {"pocket.pressure": "pressure"}
    report_sections = (
        ("Pocket radius and pressure against the Rayleigh-Plesset model (docs/METHOD.md "
         "\u00a75.2)", "sphimpact.report.gas_pocket:section_pocket"),
        ("Convergence over three cycles, with and without the remedies",
         "sphimpact.report.gas_pocket:section_pocket_convergence"),
        ("The pocket's shape: where the radial model stops applying (docs/METHOD.md "
         "\u00a75.2)", "sphimpact.report.gas_pocket:section_pocket_shape"),
        ("Pressure and velocity fields", "sphimpact.report.gas_pocket:section_pocket_fields"),
        ("Void diagnostics", "sphimpact.report.gas_pocket:section_void"),
        ("Conservation and energy", "sphimpact.report.health:section_health"),
    )

    # ------------------------------------------------------------ scene
    def check(self, data):
        """Pocket inside the liquid disc inside the tank, each ring at least
        MIN_PARTICLES_PER_SEGMENT particles thick; the half side a multiple of dx."""
        geo, dx = data["geometry"], data["numerics"]["dx"]
        R0, S0, L = geo["pocket_radius"], geo["liquid_radius"], geo["tank_size"]
        if not R0 < S0:
            raise err("geometry.pocket_radius", f"must be smaller than geometry.liquid_radius = "
                                                f"{S0!r} m (got {R0!r})")
        if not S0 < 0.5 * L:
            raise err("geometry.liquid_radius", f"must be smaller than half geometry.tank_size "
                                                f"= {0.5 * L!r} m (got {S0!r}): gas surrounds "
                                                "the liquid disc")
        half = 0.5 * L
        n = round(half / dx)
        if n < 1 or abs(n * dx - half) > 1e-9 * half:
            raise err("numerics.dx", f"must divide half the tank side (geometry.tank_size/2 = "
                                     f"{half:.6g} m is not a multiple of {dx!r} m)")
        return [("geometry.pocket_radius", R0),
                ("geometry.liquid_radius - geometry.pocket_radius", S0 - R0),
                ("geometry.tank_size/2 - geometry.liquid_radius", half - S0)]

    def describe(self, data):
        from sphimpact.pocket_theory import linear_frequency
        w = linear_frequency(_pocket(data))
        return [f"Rayleigh-Plesset linear period {2 * math.pi / w:.4g} s "
                f"(omega = {w:.4g} rad/s)"]

    # ------------------------------------------------------------ setup
    def wall_names(self, data):
        if data["geometry"]["symmetry"] == "quarter":
            return ["right", "top", "symmetry_x", "symmetry_y"]
        return ["right", "top", "left", "bottom"]

    @staticmethod
    def lattice_box(geo):
        """(lo, hi) of the particle lattice: the tank, or its quadrant x, y >= 0."""
        lo = 0.0 if geo["symmetry"] == "quarter" else -0.5 * geo["tank_size"]
        hi = 0.5 * geo["tank_size"]
        return (lo, lo), (hi, hi)

    def build(self, scene):
        import numpy as np

        from sphimpact.cases.setup import (Probe, Setup, builder_inputs, densities, pack_state,
                                           scene_lattice)
        from sphimpact.physics.eos import PREF
        g, dx, grav, phases, table = builder_inputs(scene)
        ig, il, ip = (scene.phases.index(n) for n in ("gas", "liquid", "pocket"))
        R0, S0 = g["pocket_radius"], g["liquid_radius"]
        (lo, _), (hi, _) = box = self.lattice_box(g)
        x, omega = scene_lattice(scene, *box, table)   # [refine] boxes
        r = np.hypot(x[0], x[1])
        phase = np.where(r < R0, ip, np.where(r < S0, il, ig)).astype(np.int64)
        p0 = table[ig, PREF]      # the tank gas' p0 = K
        p = np.where(phase == ip, scene.data["pocket"]["pressure"], p0)
        rho = densities(table, phase, p)
        e0, e1, zero = np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.zeros(2)
        walls = [[[hi, 0.0], -e0, zero], [[0.0, hi], -e1, zero],       # tank sides x, y = L/2
                 [[lo, 0.0], e0, zero], [[0.0, lo], e1, zero]]         # symmetry planes or sides
        probes = [Probe("pocket_centre", np.array([0.0, 0.0]), e1),
                  Probe("tank_wall", np.array([hi, 0.0]), -e0)]
        return Setup(pack_state(x, omega, rho * omega, np.zeros_like(x)), phase, table,
                     list(scene.phases), np.array(walls), probes, np.array([lo, lo]),
                     np.array([hi, hi]), p0, float("nan"), wall_names=self.wall_names(scene.data))

    # ------------------------------------------------------------ outputs
    def outputs(self, scene, result) -> dict:
        """pocket_pressure(time) and pocket_radius(time) from the pocket phase's
        recorded volume and mean pressure."""
        import numpy as np
        k = list(result.phase_names).index("pocket")
        area = AREA_FACTOR[scene.data["geometry"]["symmetry"]] * result.phase_volume[k]
        return {
            "pocket_pressure": ("Pa", "volume-weighted mean absolute pressure of the pocket gas",
                                result.phase_pressure[k].copy()),
            "pocket_radius": ("m", "equivalent radius sqrt(A/pi) of the pocket gas area A "
                                   "(full disc)", np.sqrt(area / np.pi)),
        }

    def reference(self, scene):
        return None          # no first-peak reference; see summary() and reference_model()

    def reference_model(self, scene, ds=None):
        """The Rayleigh-Plesset problem (pocket_theory.Pocket); with a run's
        Dataset, started from the SPH's initial pocket and liquid areas."""
        pk = _pocket(scene.data)
        if ds is None:
            return pk
        import dataclasses
        f = AREA_FACTOR[scene.data["geometry"]["symmetry"]]
        names = [str(n) for n in ds["phase_name"].values]
        vol = ds["phase_volume"].values[:, 0] * f
        R0 = math.sqrt(vol[names.index("pocket")] / math.pi)
        S0 = math.sqrt((vol[names.index("pocket")] + vol[names.index("liquid")]) / math.pi)
        return dataclasses.replace(pk, R0=R0, S0=S0)

    def summary(self, ds, scene):
        """Pocket cycle against the reference: first maximum of the radius, the
        pocket pressure there, the time back at the first minimum (period),
        their errors; the void diagnostics' extremes."""
        import numpy as np

        from sphimpact.pocket_theory import solve
        if "pocket_radius" not in ds:
            return {}
        t = np.asarray(ds["time"].values, dtype=float)
        R = np.asarray(ds["pocket_radius"].values, dtype=float)
        pp = np.asarray(ds["pocket_pressure"].values, dtype=float)
        out = void_summary(ds)
        pk = self.reference_model(scene, ds)
        ref = solve(pk, max(float(t[-1]), 1e-12))
        from sphimpact.workflow.analysis import first_extremum
        k_max = first_extremum(R, +1)
        if k_max is not None:
            out.update(R_max=float(R[k_max]), t_R_max=float(t[k_max]),
                       p_pocket_min=float(pp[k_max]), ref_R_max=ref.R_max,
                       ref_p_pocket_min=ref.p_min,
                       R_max_error=float(R[k_max]) / ref.R_max - 1.0,
                       p_pocket_min_error=float(pp[k_max]) / ref.p_min - 1.0)
            k_min = first_extremum(R[k_max:], -1)
            if k_min is not None:
                out.update(period=float(t[k_max + k_min]), ref_period=ref.period,
                           period_error=float(t[k_max + k_min]) / ref.period - 1.0)
        out.update(_cycles(t, R, pp, ref))
        out.update(_shape_summary(ds, scene.data["geometry"]["symmetry"], t, R))
        return out


def cycle_minima(R) -> list[int]:
    """Indices of the radius' minima that bound the cycles, the first at t = 0
    (the pocket starts compressed)."""
    from sphimpact.workflow.analysis import extrema
    return [0] + extrema(R, -1)


#: Cycles of the pocket the summary compares one by one with the lossless model
#: (issue 14's acceptance is over three full oscillations).
N_CYCLES = 3


def _cycles(t, R, pp, ref) -> dict:
    """Cycle by cycle (up to N_CYCLES), from the radius' minima (the first at
    t = 0: the pocket starts compressed): the cycle's largest radius, the
    pocket pressure there (the cycle's expansion minimum) and the cycle's
    duration, each against the model's (which repeats them every cycle); and
    the worst error over the complete cycles. The model is lossless, so the
    errors grow cycle by cycle with the scheme's damping."""
    import numpy as np
    mins = cycle_minima(R)
    out = {}
    worst = {"R_max": 0.0, "p_pocket_min": 0.0, "period": 0.0}
    n = 0
    for c in range(min(N_CYCLES, len(mins) - 1)):
        a, b = mins[c], mins[c + 1]
        k = a + int(np.argmax(R[a:b + 1]))
        err = {"R_max": R[k] / ref.R_max - 1.0, "p_pocket_min": pp[k] / ref.p_min - 1.0,
               "period": (t[b] - t[a]) / ref.period - 1.0}
        for key, e in err.items():
            out[f"cycle{c + 1}_{key}_error"] = float(e)
            if abs(e) > abs(worst[key]):
                worst[key] = float(e)
        n += 1
    out["cycles"] = n
    if n:
        out.update({f"{key}_error_worst": v for key, v in worst.items()})
    return out


#: Shape modes of the pocket's surface measured from the snapshots (METHOD §5.2,
#: §8.5): the quarter model holds the modes symmetric about both planes (n even).
SHAPE_MODES = tuple(range(2, 17))


def snapshot_geometry(ds) -> dict:
    """What the shape moments read of a run's snapshots, each variable read once
    (a lazily opened run reads the whole variable per access)."""
    import numpy as np
    out = {v: np.asarray(ds[v].values) for v in ("phase", "x", "y", "volume")}
    out["times"] = np.asarray(ds["snapshot_time"].values, dtype=float)
    out["names"] = [str(n) for n in ds["phase_name"].values]
    return out


def shape_modes(ds, symmetry: str, modes=SHAPE_MODES, surface: str = "pocket", snaps=None):
    """Relative amplitudes eps_n = |a_n|/R of the pocket surface r(theta) = R +
    sum_n a_n cos(n (theta - theta_n)) in every snapshot, from the pocket gas'
    harmonic moments (r^n e^(i n theta) is harmonic, so the interior adds
    nothing to first order):

        sum_pocket omega_i r_i^n e^(i n theta_i) = pi R^(n+1) a_n e^(i n theta_n),

    R = sqrt(A/pi) (full disc; in a quarter model the mirror images at -theta,
    pi -+ theta make the full sum 4 sum_quarter omega r^n cos(n theta) for even
    n, and zero for odd n, left out). Returns (snapshot times, modes, eps of
    shape (snapshots, modes)). An amplitude while the deformation is small:
    above 1 it only says that pocket gas lies far outside the circle (weight
    r^n: the pocket broken up, or pocket-gas particles carried into the liquid).
    ``surface = "outer"``: the liquid disc's outer surface, from the moments of
    the pocket and the liquid together (the disc r < S(theta); the annulus'
    inner contribution is the pocket's, which the pocket gas adds back).
    ``snaps``: the run's ``snapshot_geometry`` when already read."""
    import numpy as np
    g = snapshot_geometry(ds) if snaps is None else snaps
    f = AREA_FACTOR[symmetry]
    use = [n for n in modes if symmetry != "quarter" or n % 2 == 0]
    names, times = g["names"], g["times"]
    inside = [names.index("pocket")] + ([names.index("liquid")] if surface == "outer" else [])
    ph, xs, ys, ws = g["phase"], g["x"], g["y"], g["volume"]
    eps = np.full((times.size, len(use)), np.nan)
    for s in range(times.size):
        sel = np.isin(ph[s], inside)
        x, y, w = xs[s][sel], ys[s][sel], ws[s][sel]
        R = math.sqrt(f * w.sum() / math.pi)
        z = (x + 1j * y) / R                       # r^n e^(i n theta) = z^n R^n
        for c, n in enumerate(use):
            moment = (w * z ** n).sum()
            if symmetry == "quarter":
                moment = moment.real            # the images cancel the sine part
            eps[s, c] = abs(f * moment) / (math.pi * R * R)
    return times, use, eps


def _shape_summary(ds, symmetry, t, R) -> dict:
    """The pocket's shape per cycle (METHOD §8.5): the largest relative mode
    amplitude eps_n over the snapshots of each cycle (``cycle_minima``, as
    ``_cycles``) and its mode number; the initial one (the
    lattice's seed); the same for the liquid's outer surface (``outer_shape``)."""
    import numpy as np
    if "snapshot_time" not in ds or "volume" not in ds or ds["snapshot_time"].size == 0:
        return {}
    out = {}
    mins = cycle_minima(R)
    snaps = snapshot_geometry(ds)
    for surface, tag in (("pocket", "shape"), ("outer", "outer_shape")):
        times, use, eps = shape_modes(ds, symmetry, surface=surface, snaps=snaps)
        out[f"{tag}_initial"] = float(eps[0].max())
        out[f"{tag}_initial_mode"] = int(use[int(eps[0].argmax())])
        for c in range(min(N_CYCLES, len(mins) - 1)):
            m = (times >= t[mins[c]]) & (times <= t[mins[c + 1]])
            if m.any():
                e = eps[m]
                s, n = np.unravel_index(int(np.argmax(e)), e.shape)
                out[f"cycle{c + 1}_{tag}_max"] = float(e[s, n])
                out[f"cycle{c + 1}_{tag}_mode"] = int(use[n])
    return out


def _pocket(data):
    """The Rayleigh-Plesset problem of a resolved scene's data (full disc)."""
    from sphimpact.pocket_theory import Pocket
    g = data["geometry"]
    ph = data["phases"]
    gas, liquid, pocket = ph["gas"], ph["liquid"], ph["pocket"]
    return Pocket(R0=g["pocket_radius"], S0=g["liquid_radius"], area_tank=g["tank_size"] ** 2,
                  rho=liquid["rho0"], p_pocket=data["pocket"]["pressure"],
                  p0=gas["rho0"] * gas["c0"] ** 2 / gas["gamma"], gamma=gas["gamma"],
                  gamma_pocket=pocket["gamma"])


CASE = GasPocket2D()
