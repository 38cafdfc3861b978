"""What a scene kind is: the :class:`Case` interface (PyClaw's setup, PySPH's
Application).

A case module ``cases/<kind>.py`` defines ``CASE = <a Case subclass>()`` and
ships its built-in scene ``cases/<kind>.toml`` (every key with its default,
documented); cases/__init__.py finds it, so a new kind is those two files.
Everything else asks the case: the scene layer (dimension, phases, key
specs, cross-checks, walls), the engine (the initial particles, probes and
walls: :meth:`Case.build`), the workflow (derived quantities, Froude-scaled
keys, the semi-analytic reference, summary metrics, cost estimate) and the
report (its sections). No kind name appears outside its module.

Case modules stay light at import (no numpy): the CLI loads and validates
scenes before anything heavy; the builder imports numpy when it runs.
"""
from __future__ import annotations

import math
from typing import Any

from sphimpact.config.specs import Spec

__all__ = ["Case", "MIN_PARTICLES_PER_SEGMENT"]

#: Every segment bounding dx (Case.check) holds at least this many particles.
MIN_PARTICLES_PER_SEGMENT = 4


class Case:
    """One scene kind. Subclasses set the class attributes and override the
    methods that apply; the defaults describe a kind with no reference model,
    no summary metrics beyond the generic ones and no report sections."""

    #: The kind's name: the module name and the stem of its built-in TOML.
    kind: str = ""
    #: Spatial dimension (1, 2, 3).
    dim: int = 1
    #: The phases the kind uses, in phase-id order; () = every [phases] table.
    fixed_phases: tuple[str, ...] = ()
    #: Specs of the kind's own keys ("geometry.tank_width": LENGTH, ...); a key
    #: of the built-in TOML without a spec here or in the generic/effect specs
    #: is checked against the type of its default.
    specs: dict[str, Spec] = {}
    #: Keys scaled under Froude scaling besides the generic ones (every
    #: geometry.* key is a length; numerics.dx, t_end, output.snapshot_every,
    #: phases.*.c0 and p_ref are handled generically): key -> quantity, one of
    #: "length", "time", "velocity", "pressure", "sound_speed".
    scaled_keys: dict[str, str] = {}
    #: Key of the liquid height h in the impact number S = rho_l g h / p0.
    impact_height: str | None = None
    #: Index of the probe used for the first peak of index.csv and the reports.
    main_probe: int = 0
    #: The kind builds its particles on one lattice and takes refinement zones
    #: ([refine], config/refine.py; cases/setup.graded_lattice).
    refinable: bool = False
    #: Phases the kind's builder adds as markers of a declared phase (marker ->
    #: parent: the same fluid, relabelled during the run); the report counts a
    #: marker's mass with its parent's (report/health.py).
    marker_phases: dict[str, str] = {}
    #: Report sections: (title, "module:function"), function(sweep, runs, figs)
    #: -> html or None (report/builder.py calls them for this kind's runs).
    report_sections: tuple[tuple[str, str], ...] = ()

    # ------------------------------------------------------------ scene
    def phases(self, data: dict) -> list[str]:
        """Phase names in phase-id order."""
        if self.fixed_phases:
            return list(self.fixed_phases)
        return list(data.get("phases", {}))

    def check(self, data: dict) -> list[tuple[str, float]]:
        """Cross-checks of a resolved scene (raise InputError naming the key);
        returns the (label, length) segments that bound dx (each must hold
        MIN_PARTICLES_PER_SEGMENT particles)."""
        return []

    def has_walls(self, data: dict) -> bool:
        """Whether the scene has walls (implies the ``walls`` effect)."""
        return True

    def wall_names(self, data: dict) -> list[str]:
        """Names of the scene's walls and symmetry planes, in the order of the
        wall table :meth:`build` makes (``wall_motion.wall`` names one)."""
        return []

    def describe(self, data: dict) -> list[str]:
        """Extra lines of ``sphimpact scenes`` for this kind."""
        return []

    # ------------------------------------------------------------ setup
    def build(self, scene):
        """The initial particles, walls and probes (cases/setup.Setup)."""
        raise NotImplementedError

    def particle_count(self, data: dict) -> int:
        """Particles of the scene, computed from its keys (no particle is made):
        for a refinable kind, its graded lattice (config/refine.graded_count)."""
        if not self.refinable:
            raise NotImplementedError
        from sphimpact.config.refine import boxes, graded_count
        return graded_count(*self.lattice_box(data["geometry"]), data["numerics"]["dx"],
                            boxes(data, self.dim))

    @staticmethod
    def lattice_box(geo: dict) -> tuple[tuple, tuple]:
        """(lo, hi) of the particle lattice of a refinable kind, from [geometry]."""
        raise NotImplementedError

    # ------------------------------------------------------------ workflow
    def quantities(self, scene) -> dict:
        """Derived quantities of the calculation matrix (--dry-run, index.csv,
        campaign ``expect`` checks): dx, gas and liquid properties, density
        ratio, p0 and, with ``impact_height``, the impact number S."""
        from sphimpact.theory import impact_number, perfect_gas_p0
        out = {"dx": scene.get("numerics.dx")}
        phases = scene.data["phases"]
        gas = next((n for n in scene.phases if phases[n]["eos"] == "perfect_gas"), None)
        liq = next((n for n in scene.phases if phases[n]["eos"] == "tait"), None)
        if gas:
            g = phases[gas]
            out.update(rho_gas=g["rho0"], c_gas=g["c0"], gamma_gas=g["gamma"],
                       p0=perfect_gas_p0(g["rho0"], g["c0"], g["gamma"]))
        if liq:
            out.update(rho_liquid=phases[liq]["rho0"], c_liquid=phases[liq]["c0"])
        if gas and liq:
            out["density_ratio"] = out["rho_gas"] / out["rho_liquid"]
            g = scene.get("scene.gravity")
            if self.impact_height is not None:      # (no gravity: no impact number)
                out["impact_number"] = (impact_number(out["rho_liquid"], g,
                                                      scene.get(self.impact_height), out["p0"])
                                        if g > 0 else math.nan)
        return out

    def reference(self, scene) -> Any:
        """Semi-analytic first-peak reference (attributes p0, p_peak, t_peak),
        or None."""
        return None

    def monitor(self, scene, setup):
        """A check the run makes between steps (engine/driver.py), or None: an
        object with ``next_check(t)`` (the simulated time of its next check,
        inf: none), ``check(engine, y, t)`` (it may read the particles,
        ``engine.particles(y)``, and relabel them, ``engine.set_phase``) and
        ``attrs()`` (run attributes it found, stored with the run)."""
        return None

    def outputs(self, scene, result) -> dict:
        """Kind-specific time series of a run, stored with it: name -> (units,
        long_name, (n_time,) values) from the RunResult (io/result.py)."""
        return {}

    def summary(self, ds, scene) -> dict:
        """Kind-specific metrics of a stored run (xarray Dataset) for index.csv."""
        return {}

    def cost(self, scene) -> float:
        """Particle-RHS estimate (sweeps run the most expensive first):
        particles times the steps of the estimate's rule (config/estimate.py
        initial_step) times the integrator's right-hand sides per step."""
        from sphimpact.config.estimate import initial_step, rhs_per_step
        return (float(self.particle_count(scene.data)) * initial_step(scene)[1]
                * rhs_per_step(scene.data))

    # ------------------------------------------------------------ helpers
    @staticmethod
    def count(length: float, dx: float) -> int:
        """Particles along a segment of ``length`` at spacing dx."""
        return int(round(length / dx)) if dx > 0 and math.isfinite(length / dx) else 0

    def __repr__(self):
        return f"<case {self.kind} ({self.dim}D)>"


def void_summary(ds) -> dict:
    """The void diagnostics' extremes of a run (docs/METHOD.md §3.4): the
    smallest filling ratio, the same away from walls and the interface (runs
    that record it), the most void-flagged particles, the largest |void
    fraction|."""
    import numpy as np
    out = {"filling_min": float(np.nanmin(ds["filling_min"].values)),
           "void_particles_max": float(np.nanmax(ds["void_particles"].values)),
           "void_fraction_max": float(np.nanmax(np.abs(ds["void_fraction"].values)))}
    if "filling_min_bulk" in ds and np.isfinite(ds["filling_min_bulk"].values).any():
        out["filling_min_bulk"] = float(np.nanmin(ds["filling_min_bulk"].values))
    return out
