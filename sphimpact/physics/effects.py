"""Effects: the physics a scene calls for, and nothing else (docs/METHOD.md §6).

Each effect is one registry entry (:class:`Effect`) holding everything the
Python side needs: the scene rule that implies it, its scene keys (checked
by config/scene.py), the work arrays it owns (allocated by the engine only
when it is active), the halo depth its pair terms need (parallel/
decomposition.py), the time-step limit it adds and the diagnostics columns it
records. Its compiled switch is its name: engine/assembly.py builds the
switch set ``Switches`` (one field per effect) from this registry, and the
stepper (engine/stepper.py) freezes it into the code of one effect set, so a
branch on an absent effect is removed before compilation (no per-pair branch,
no array, none of its loops compiled).

Adding an effect: its entry here, its compiled pieces in physics/<name>.py,
and its hook in the stage (engine/stepper.py). Nothing else: scene keys,
switches, arrays, halo, output columns follow from the entry.

This module is light (no numpy, no numba): the CLI validates scenes with it
before the engine is imported.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

from sphimpact.config.specs import (Bool, Choice, Num, NumList, Spec, WallRef, err, positive,
                                    rest_pressures)
from sphimpact.physics.phase_table import DLIM, MRAT, PMIN

__all__ = ["Effect", "Key", "WorkArray", "Column", "EFFECTS", "EFFECT_NAMES", "SWITCH_NAMES",
           "KEY_PATHS",
           "effect", "effect_index", "effect_keys", "key_index", "key_value", "key_values",
           "muscl_on"]


@dataclass(frozen=True)
class Key:
    """A scene key an effect reads: dotted path, spec, default. A key missing
    from a kind's built-in scene is optional there: valid, and in the resolved
    scene only when given (so content hashes do not change when an effect is
    added)."""
    path: str
    spec: Spec
    default: Any


@dataclass(frozen=True)
class WorkArray:
    """A work array the effect owns (a field of the engine's Workspace):
    ``shape(d, n, n_threads)`` when the effect is active; an absent effect's
    array is empty (same number of dimensions, no memory)."""
    name: str
    shape: Callable[[int, int, int], tuple]
    dtype: str = "float64"
    fill: float | None = None       # initial value (None: uninitialised)
    doc: str = ""


@dataclass(frozen=True)
class Column:
    """A per-step diagnostics column the effect records (a ``(time,)``
    variable of the output file). The stage hook writes it into the step's
    diagnostics vector at ``par.effect_rows[effect index] + k``; under MPI the
    ranks' values are combined by ``reduce`` ("sum", "min" or "max")."""
    name: str
    units: str
    long_name: str
    reduce: str = "sum"


@dataclass(frozen=True)
class Effect:
    name: str
    doc: str
    implied: Callable[[Any], bool]          # scene -> is the effect called for?
    keys: tuple[Key, ...] = ()
    arrays: tuple[WorkArray, ...] = ()
    halo_supports: int = 1                  # kernel supports an owned particle's terms reach
    dt_limit: str = ""                      # the time-step limit it adds (applied in the stepper)
    columns: tuple[Column, ...] = ()
    required: str = ""                      # non-empty: cannot be disabled where implied (why)
    meta: dict = field(default_factory=dict)
    #: cross-check of its keys in a resolved scene, check(case, data): raises
    #: InputError naming the key (config/scene.py, after the per-key specs)
    check: Callable[[Any, dict], None] | None = None
    #: False: the effect acts through the values of the phase table (a column
    #: the engine fills only when it is active), so it has no compiled switch
    #: and no stepper variant of its own
    switch: bool = True
    #: (column of the phase table, inert value): the column such an effect acts
    #: through, which the engine sets to the inert value where the effect is off
    phase_column: tuple[int, float] | None = None


#: Laws of a moving wall (physics/wall_motion.py): displacement s(t) along the
#: wall's inward normal.
MOTION_LAWS = ("none", "constant", "ramp", "sinusoid", "table")

#: The wall_motion keys each law reads (the others must not be given).
_LAW_KEYS = {"constant": ("velocity", "start"), "ramp": ("velocity", "ramp_time", "start"),
             "sinusoid": ("amplitude", "period", "start"), "table": ("times", "displacements")}
_LAW_REQUIRED = {"constant": ("velocity",), "ramp": ("velocity", "ramp_time"),
                 "sinusoid": ("amplitude", "period"), "table": ("times", "displacements")}


def _check_wall_ref(case, data: dict, field: str, name) -> None:
    """``name`` (the value of ``field``) is one of the kind's walls."""
    names = case.wall_names(data)
    if name not in names:
        raise err(field, f"unknown wall {name!r} for kind {case.kind!r}; its walls: "
                         f"{', '.join(names) or 'none'}")


def _check_wall_motion(case, data: dict) -> None:
    """The moving wall exists, the law has its keys and no other's, a table's
    times increase (physics/wall_motion.py)."""
    wm = data.get("wall_motion", {})
    law = wm.get("law", "none")
    given = [k for k in wm if k not in ("law", "wall")]
    if law == "none":
        if given or "wall" in wm:
            k = (given + ["wall"])[0]
            raise err(f"wall_motion.{k}", 'has no effect with wall_motion.law = "none"; set law '
                                          f'to one of {", ".join(MOTION_LAWS[1:])} or remove it')
        return
    names = case.wall_names(data)
    if "wall" not in wm:
        raise err("wall_motion.wall", f"missing: name the moving wall, one of {', '.join(names)}"
                  if names else "missing, and this scene has no walls")
    _check_wall_ref(case, data, "wall_motion.wall", wm["wall"])
    for k in given:
        if k not in _LAW_KEYS[law]:
            raise err(f"wall_motion.{k}", f"is not used by law {law!r} (it reads "
                                          f"{', '.join(_LAW_KEYS[law])}); remove it")
    for k in _LAW_REQUIRED[law]:
        if k not in wm:
            raise err(f"wall_motion.{k}", f"missing: law {law!r} needs "
                                          f"{', '.join(_LAW_REQUIRED[law])}")
    if law == "table":
        t, s = wm["times"], wm["displacements"]
        if len(t) < 2 or len(t) != len(s):
            raise err("wall_motion.displacements", f"needs one value per time and at least 2 "
                                                   f"rows (got {len(t)} times, {len(s)} values)")
        if any(b <= a for a, b in zip(t, t[1:])) or t[0] < 0:
            raise err("wall_motion.times", "must be >= 0 and increase strictly (seconds from "
                                           "the run's start)")
        if s[0] != 0.0:
            raise err("wall_motion.displacements", "must start at 0 m (the wall starts where "
                                                   f"the scene puts it; got {s[0]!r})")


#: The keys of a spring-mounted wall (physics/spring_wall.py); the others default.
_SPRING_REQUIRED = ("name", "mass", "stiffness")


def _check_spring_wall(case, data: dict) -> None:
    """A spring-mounted wall names one of the scene's walls, has its mass and
    stiffness, and is not also a prescribed moving wall."""
    sw = data.get("wall", {})
    if not sw:
        return
    names = case.wall_names(data)
    for k in _SPRING_REQUIRED:
        if k not in sw:
            hint = (f"name the spring-mounted wall, one of {', '.join(names)}" if k == "name"
                    else "a spring-mounted wall needs wall.name, wall.mass and wall.stiffness")
            raise err(f"wall.{k}", f"missing: {hint}" if names else
                      "this scene has no walls to mount on a spring; remove the [wall] table")
    _check_wall_ref(case, data, "wall.name", sw["name"])
    if data.get("wall_motion", {}).get("law", "none") != "none":
        raise err("wall.name", "a scene has either a prescribed moving wall (wall_motion) or a "
                               "spring-mounted wall ([wall]), not both: remove one")


def _check_structure(case, data: dict) -> None:
    """A structure needs a case that places one, and the scheme options its
    boundary particles support (docs/METHOD.md §3.10)."""
    if not data.get("structure"):
        return
    if not getattr(case, "has_structure", False):
        raise err("structure", f"kind {case.kind!r} has no elastic structure; remove the "
                               "[structure] table (kinds with one: elastic_obstacle_2d)")
    if data.get("numerics", {}).get("renormalization", False):
        raise err("numerics.renormalization", "the structure's boundary particles do not "
                                              "enter the correction matrices: set "
                                              "renormalization = false")
    if data.get("numerics", {}).get("shifting", False):
        raise err("numerics.shifting", "shifting does not see the structure's boundary "
                                       "particles yet: set shifting = false")


def _check_wall_panel(case, data: dict) -> None:
    """A wall panel names a wall of a 2D scene, its span increases, and the
    wall is not also moved (docs/METHOD.md §3.11)."""
    pn = data.get("panel", {})
    if not pn:
        return
    names = case.wall_names(data)
    if case.dim != 2:
        raise err("panel", f"an elastic wall panel is 2D; kind {case.kind!r} is {case.dim}D: "
                           "remove the [panel] table")
    if "wall" not in pn:
        raise err("panel.wall", f"missing: name the wall holding the panel, one of "
                                f"{', '.join(names)}")
    _check_wall_ref(case, data, "panel.wall", pn["wall"])
    lo, hi = pn.get("bottom", 0.0), pn.get("top", 1.0)
    if not hi > lo:
        raise err("panel.top", f"must be above panel.bottom = {lo!r} m (the span along the "
                               f"wall; got {hi!r})")
    if data.get("wall") or data.get("wall_motion", {}).get("law", "none") != "none":
        raise err("panel.wall", "a scene with a wall panel has no spring-mounted or moving "
                                "wall ([wall], [wall_motion]): remove one")


def _check_shifting_surface(case, data: dict) -> None:
    """The surface rule restricts the Fickian shift: it needs numerics.shifting
    (the wall standoff does not: it corrects v0 = u as well as a shifted v0)."""
    num = data.get("numerics", {})
    if num.get("shifting_surface", False) and not num.get("shifting", False):
        raise err("numerics.shifting_surface", "is a rule of shifting: set numerics.shifting "
                                               "= true, or shifting_surface = false")


def muscl_on(data: dict) -> bool:
    """MUSCL as the engine will run it: numerics.muscl (or its default), unless
    [effects] disable drops it."""
    return (bool(data.get("numerics", {}).get("muscl", effect_keys()["numerics.muscl"].default))
            and "muscl" not in data.get("effects", {}).get("disable", []))


def first_order_wall_phases(data: dict, names) -> list[str]:
    """The phases of ``names`` whose wall pairs stay first order under
    numerics.wall_muscl (phases.<name>.wall_muscl = false; the phase table's WFO)."""
    return [n for n in names if not data["phases"][n].get("wall_muscl", True)]


def _check_wall_muscl(case, data: dict) -> None:
    """MUSCL on the wall pairs needs MUSCL's gradients, and the plain wall loop;
    the approach rule and the per-phase choice (phases.<name>.wall_muscl) are
    rules of its wall pairs, and at least one phase must take them."""
    names = case.phases(data)
    if not data.get("numerics", {}).get("wall_muscl", False):
        if data.get("numerics", {}).get("wall_approach_upwind", False):
            raise err("numerics.wall_approach_upwind", "is a rule of the MUSCL wall pairs: set "
                                                       "numerics.wall_muscl = true, or "
                                                       "wall_approach_upwind = false")
        for n in names:
            if "wall_muscl" in data["phases"][n]:
                raise err(f"phases.{n}.wall_muscl", "selects the phases of the MUSCL wall "
                                                    "pairs: set numerics.wall_muscl = true, "
                                                    "or remove it")
        return
    if len(first_order_wall_phases(data, names)) == len(names):
        raise err(f"phases.{names[-1]}.wall_muscl", "is false for every phase, so no wall pair "
                                                    "takes MUSCL states: set numerics.wall_muscl "
                                                    "= false instead")
    if not muscl_on(data):
        raise err("numerics.wall_muscl", "reconstructs with MUSCL's gradients: set "
                                         "numerics.muscl = true, or wall_muscl = false")
    if data.get("wall"):
        raise err("numerics.wall_muscl", "is not available with a spring-mounted wall (its wall "
                                         "loop is first order): set wall_muscl = false")


def _phase_gives(key: str):
    """The scene rule of a phase-table effect: a phase in use gives phases.<name>.<key>."""
    def implied(scene) -> bool:
        return any(key in scene.data["phases"][name] for name in scene.phases)
    return implied


def _check_cavitation(case, data: dict) -> None:
    """A liquid cavitates below its rest pressure, never at rest."""
    names = case.phases(data)
    pref = rest_pressures(data["phases"], names)
    for n in names:
        pc = data["phases"][n].get("p_cavitation")
        if pc is not None and pc >= pref[n]:
            raise err(f"phases.{n}.p_cavitation",
                      f"{pc:g} Pa is not below the liquid's rest pressure {pref[n]:g} Pa "
                      "(at rest it would cavitate): give a lower one, e.g. 2339 Pa (water's vapour "
                      "pressure at 20 C)")


def _check_low_dissipation(case, data: dict) -> None:
    """The limiter is one of the acoustic (linearised) solver."""
    riemann = data.get("numerics", {}).get("riemann", "acoustic")
    for n in case.phases(data):
        if "dissipation_limiter" in data["phases"][n] and riemann != "acoustic":
            raise err(f"phases.{n}.dissipation_limiter",
                      f'limits the acoustic Riemann solver\'s dissipation (numerics.riemann is '
                      f'"{riemann}"): set numerics.riemann = "acoustic" or remove it')


def _threads(nt: int) -> int:
    """Per-thread copies exist only with more than one thread (engine/threads.py)."""
    return nt if nt > 1 else 0


#: The effects in assembly order (the order of the ``effects`` attribute of
#: every output file).
EFFECTS: tuple[Effect, ...] = (
    Effect(
        "gravity",
        "body force m g on every particle; hydrostatic wall-ghost pressure and "
        "well-balanced first-order pair states (physics/gravity.py)",
        implied=lambda scene: key_value(scene, "scene.gravity") > 0,
        keys=(Key("scene.gravity", Num("m/s^2", lambda v: v >= 0,
                                       "must be >= 0 m/s^2 (a magnitude; gravity always "
                                       "acts along -x)"), 9.81),),
        dt_limit="dt <= 0.25 sqrt(h_min / g)",
    ),
    Effect(
        "walls",
        "mirror-particle walls and symmetry planes (slip), wall pair loop (physics/walls.py)",
        implied=lambda scene: scene.case.has_walls(scene.data),
        keys=(Key("numerics.wall_reflection", Bool(), False),),
        arrays=(WorkArray("reflections", lambda d, n, nt: (1,), fill=0.0,
                          doc="reflections at walls in the current step (walls.reflect_at_walls)"),),
        columns=(Column("wall_reflections", "1", "particles reflected back into the fluid at "
                        "a wall in the step (a safeguard: 0 in a healthy run)", reduce="sum"),),
    ),
    Effect(
        "interface",
        "gas-liquid interface: contact-moving Riemann flux between phases, no mass flux "
        "(physics/fluxes.py)",
        implied=lambda scene: len(scene.phases) >= 2,
        required="a scene with two phases",
    ),
    Effect(
        "muscl",
        "second-order MUSCL reconstruction of p and u within a phase (gradient pass, "
        "physics/muscl.py)",
        implied=lambda scene: bool(key_value(scene, "numerics.muscl")),
        keys=(Key("numerics.muscl", Bool(), True),
              Key("numerics.limiter", Choice("limiter", ("minmod", "vanleer")), "vanleer")),
        arrays=(WorkArray("bsame", lambda d, n, nt: (n, d, d),
                          doc="same-phase moment matrices M_i, then B_i (upper triangle summed)"),
                WorkArray("grad", lambda d, n, nt: (n, 1 + d, d),
                          doc="renormalised gradients of (p, u_0, .., u_{d-1})"),
                WorkArray("tbm", lambda d, n, nt: (_threads(nt), n, d, d), fill=0.0,
                          doc="per-thread moment sums (engine/threads.py)"),
                WorkArray("tbg", lambda d, n, nt: (_threads(nt), n, 1 + d, d), fill=0.0,
                          doc="per-thread gradient sums")),
        halo_supports=2,     # a pair (i, j) reads j's gradient: j's neighbours
    ),
    Effect(
        "renormalization",
        "first-order consistent gradients: correction matrices B_i in A_ij "
        "(physics/renormalisation.py)",
        implied=lambda scene: bool(key_value(scene, "numerics.renormalization")),
        keys=(Key("numerics.renormalization", Bool(), True),),
        arrays=(WorkArray("ball", lambda d, n, nt: (n, d, d),
                          doc="correction matrices B_i over every neighbour"),),
        halo_supports=2,     # A_ij reads B_j: j's neighbours
    ),
    Effect(
        "shifting",
        "the transport velocity v0 = u + du: particle shifting (numerics.shifting), none "
        "across the interface, with numerics.shifting_surface none within a support of a "
        "free surface (physics/shifting.py); with numerics.wall_standoff, alone or with the "
        "shift, no approach to the walls closer than that fraction of the spacing "
        "(physics/walls.py)",
        # the transport-velocity block: the Fickian shift, or the wall standoff alone
        implied=lambda scene: (bool(key_value(scene, "numerics.shifting"))
                               or key_value(scene, "numerics.wall_standoff") > 0),
        keys=(Key("numerics.shifting", Bool(), False),
              Key("numerics.shifting_coefficient",
                  Num("", lambda v: 0 < v <= 10, "must be in (0, 10] (shifting velocity "
                                                 "= coefficient * h * phase speed * grad C)"),
                  2.0),
              Key("numerics.wall_standoff",
                  Num("", lambda v: 0 <= v < 1, "must be in [0, 1) (a fraction of the particle "
                                                "spacing; 0: off)"), 0.0),
              Key("numerics.shifting_surface", Bool(), False),
              Key("numerics.shifting_local_speed", Bool(), False)),
        arrays=(WorkArray("v0s", lambda d, n, nt: (d, n), fill=0.0,
                          doc="transport velocity v0 = u + du"),
                WorkArray("sgrad", lambda d, n, nt: (d, n), doc="concentration gradient"),
                WorkArray("sspeed", lambda d, n, nt: (n,),
                          doc="squared local speed scale U_i^2 (numerics.shifting_local_speed)"),
                WorkArray("sflag", lambda d, n, nt: (n,), dtype="int8",
                          doc="not shifted: 1 a neighbour of the other phase; 2 at a free "
                              "surface, 3 a neighbour of one (numerics.shifting_surface)")),
        halo_supports=2,     # v0_j and j's interface flag: j's neighbours
        check=_check_shifting_surface,
    ),
    Effect(
        "wall_motion",
        "a wall moving along its normal by a prescribed law: ghosts carry the wall velocity, "
        "probes on it move with it (physics/wall_motion.py)",
        implied=lambda scene: key_value(scene, "wall_motion.law") != "none",
        keys=(Key("wall_motion.law", Choice("wall-motion law", MOTION_LAWS), "none"),
              Key("wall_motion.wall", WallRef(), ""),
              Key("wall_motion.velocity", Num("m/s"), 0.0),
              Key("wall_motion.ramp_time", Num("s", lambda v: v > 0,
                                               "must be a positive time in s"), 1.0),
              Key("wall_motion.amplitude", Num("m"), 0.0),
              Key("wall_motion.period", Num("s", lambda v: v > 0,
                                            "must be a positive time in s"), 1.0),
              Key("wall_motion.start", Num("s", lambda v: v >= 0,
                                           "must be a time >= 0 s (from the run's start)"), 0.0),
              Key("wall_motion.times", NumList("s"), ()),
              Key("wall_motion.displacements", NumList("m"), ())),
        halo_supports=1,
        columns=(Column("wall_displacement", "m", "displacement of the moving wall along its "
                        "inward normal", reduce="max"),
                 Column("wall_velocity", "m s-1", "velocity of the moving wall along its "
                        "inward normal", reduce="max")),
        check=_check_wall_motion,
    ),
    Effect(
        "spring_wall",
        "a rigid wall on a spring and a damper, moved by the fluid's wall force: its state "
        "integrated in the RK stages, ghosts carry its velocity, probes on it move with it "
        "(physics/spring_wall.py)",
        implied=lambda scene: bool(scene.data.get("wall")),
        keys=(Key("wall.name", WallRef(), ""),
              Key("wall.mass", Num("kg/m^2", lambda v: v > 0,
                                   "must be a positive mass per wall area in kg/m^2"), 1.0),
              Key("wall.stiffness", Num("Pa/m", lambda v: v >= 0,
                                        "must be >= 0 Pa/m (spring force per area and "
                                        "displacement)"), 0.0),
              Key("wall.damping", Num("Pa s/m", lambda v: v >= 0,
                                      "must be >= 0 Pa s/m (damper force per area and "
                                      "velocity)"), 0.0),
              Key("wall.back_pressure", Num("Pa", lambda v: v >= 0,
                                            "must be an absolute pressure >= 0 Pa (behind the "
                                            "wall; default: the scene's p0)"), float("nan"))),
        columns=(Column("spring_displacement", "m", "displacement of the spring-mounted wall "
                        "along its inward normal", reduce="max"),
                 Column("spring_velocity", "m s-1", "velocity of the spring-mounted wall along "
                        "its inward normal", reduce="max"),
                 Column("spring_pressure", "Pa", "fluid pressure on the spring-mounted wall "
                        "(normal wall-pair force per area, last stage)", reduce="max"),
                 Column("spring_dissipated", "J m-2", "energy dissipated by the wall's damper "
                        "per unit wall area", reduce="max"),
                 Column("spring_work", "J m-2", "work of the fluid on the spring-mounted wall "
                        "per unit wall area", reduce="max")),
        check=_check_spring_wall,
    ),
    Effect(
        "structure",
        "an elastic structure (co-rotational beam) coupled to the fluid through boundary "
        "particles on its section: its state integrated in the RK stages, the fluid's "
        "pressure back onto it (physics/structure.py)",
        implied=lambda scene: bool(scene.data.get("structure")),
        keys=(Key("structure.youngs_modulus", positive("Young's modulus", "Pa"),
                  1.0e6),
              Key("structure.density", positive("density", "kg/m^3"), 2500.0),
              Key("structure.thickness", positive("thickness", "m"), 0.012),
              Key("structure.elements", Num("", lambda v: v >= 1 and float(v).is_integer(),
                                            "must be a whole number of beam elements >= 1"), 8),
              Key("structure.self_weight", Bool(), False)),
        dt_limit="dt <= 1.2 x the beam's central-difference limit 2 / omega_max",
        columns=(Column("structure_dx", "m", "horizontal displacement of the structure's "
                        "marker point", reduce="max"),
                 Column("structure_dy", "m", "vertical displacement of the structure's "
                        "marker point", reduce="max"),
                 Column("structure_force_x", "N m-1", "horizontal force of the fluid on the "
                        "structure per unit depth (last stage)", reduce="max"),
                 Column("structure_force_y", "N m-1", "vertical force of the fluid on the "
                        "structure per unit depth (last stage)", reduce="max"),
                 Column("structure_work", "J m-1", "work of the fluid on the structure per "
                        "unit depth", reduce="max"),
                 Column("structure_kinetic", "J m-1", "kinetic energy of the structure per "
                        "unit depth", reduce="max"),
                 Column("structure_strain", "J m-1", "strain energy of the structure per unit "
                        "depth", reduce="max")),
        check=_check_structure,
    ),
    Effect(
        "wall_panel",
        "an elastic panel in a wall (a clamped plate strip, clamped-clamped beam modes, "
        "geometrically linear): its ghosts carry its velocity, the wall pairs' force loads "
        "its modes, its state integrated in the RK stages (physics/wall_panel.py)",
        implied=lambda scene: bool(scene.data.get("panel")),
        keys=(Key("panel.wall", WallRef(), ""),
              Key("panel.bottom", Num("m"), 0.0),
              Key("panel.top", Num("m"), 1.0),
              Key("panel.thickness", positive("thickness", "m"), 0.1),
              Key("panel.youngs_modulus", positive("Young's modulus", "Pa"), 1.0e10),
              Key("panel.density", positive("density", "kg/m^3"), 700.0),
              Key("panel.modes", Num("", lambda v: 1 <= v <= 12 and float(v).is_integer(),
                                     "must be a whole number of modes from 1 to 12"), 4),
              Key("panel.damping_ratio", Num("", lambda v: 0 <= v < 1,
                                             "must be a damping ratio in [0, 1)"), 0.0),
              Key("panel.back_pressure", Num("Pa", lambda v: v >= 0,
                                             "must be an absolute pressure >= 0 Pa (behind the "
                                             "panel; default: the scene's p0)"), float("nan"))),
        dt_limit="dt <= 1 / omega of the panel's highest mode; dt <= rho_s t / max rho c near it",
        columns=(Column("panel_deflection", "m", "deflection of the wall panel at mid-span "
                        "along the wall's inward normal", reduce="max"),
                 Column("panel_deflection_max", "m", "deflection of largest magnitude along "
                        "the wall panel's span (signed)", reduce="max"),
                 Column("panel_force", "N m-1", "normal force of the fluid on the wall panel "
                        "per unit depth, along the wall's inward normal (last stage)",
                        reduce="max"),
                 Column("panel_work", "J m-1", "work of the fluid on the wall panel per unit "
                        "depth", reduce="max"),
                 Column("panel_energy", "J m-1", "mechanical energy of the wall panel per unit "
                        "depth: kinetic + strain - back pressure x displaced area",
                        reduce="max")),
        check=_check_wall_panel,
    ),
    Effect(
        "cavitation",
        "one-fluid pressure cut-off: a liquid's pressure, Riemann and contact pressures "
        "floored at its phases.<name>.p_cavitation (physics/eos.py, physics/fluxes.py)",
        implied=_phase_gives("p_cavitation"),
        check=_check_cavitation,
        switch=False,
        phase_column=(PMIN, -math.inf),   # max(p, -inf) = p: the floor is inert
    ),
    Effect(
        "low_dissipation",
        "a liquid's acoustic Riemann solver with the dissipation limiter "
        "phases.<name>.dissipation_limiter (Zhang, Hu & Adams 2017; physics/riemann.py) in its "
        "same-phase pairs and in its wall pairs that leave the wall",
        implied=_phase_gives("dissipation_limiter"),
        check=_check_low_dissipation,
        switch=False,
        phase_column=(DLIM, 0.0),         # eta = 0: the plain acoustic solver
    ),
    Effect(
        "mass_ratio_limit",
        "no ALE mass flux in a same-phase pair whose masses differ by more than the phase's "
        "phases.<name>.max_mass_ratio: such a pair takes the contact interface of a two-phase "
        "pair, so that no particle is drained far below its neighbours (physics/fluxes.py)",
        implied=_phase_gives("max_mass_ratio"),
        switch=False,
        phase_column=(MRAT, math.inf),    # inf: every same-phase pair exchanges mass
    ),
    Effect(
        "wall_muscl",
        "MUSCL states on the wall pairs of a phase too: the ghost's gradient is its source's "
        "mirrored, so a wall or symmetry plane is no more dissipative than the interior "
        "(physics/fluxes.py contact_loop, physics/walls.py ghost_slopes); with "
        "numerics.wall_approach_upwind, a particle approaching its own mirror keeps the "
        "first-order state there (the wall's impermeability); a phase with "
        "phases.<name>.wall_muscl = false keeps first-order wall pairs",
        implied=lambda scene: (bool(key_value(scene, "numerics.wall_muscl"))
                               and scene.case.has_walls(scene.data)),
        keys=(Key("numerics.wall_muscl", Bool(), False),
              # read through the phase table's WAPP column (cases/setup.builder_inputs)
              Key("numerics.wall_approach_upwind", Bool(), False)),
        halo_supports=2,     # a wall pair reads the gradient of the ghost's source j
        check=_check_wall_muscl,
    ),
)

EFFECT_NAMES: tuple[str, ...] = tuple(e.name for e in EFFECTS)
#: The effects with a compiled switch (engine/stepper.Switches), in registry order.
SWITCH_NAMES: tuple[str, ...] = tuple(e.name for e in EFFECTS if e.switch)
_BY_NAME = {e.name: e for e in EFFECTS}

#: Every effect key, in registry order: the compiled stepper reads the
#: numeric ones as ``par.keys[key_index(path)]`` (engine/stepper.py).
KEY_PATHS: tuple[str, ...] = tuple(k.path for e in EFFECTS for k in e.keys)


def effect(name: str) -> Effect:
    return _BY_NAME[name]


def effect_index(name: str) -> int:
    """Position of an effect in the registry (index of ``par.effect_rows``)."""
    return EFFECT_NAMES.index(name)


def key_index(path: str) -> int:
    """Position of an effect key in ``par.keys``."""
    return KEY_PATHS.index(path)


def key_values(scene) -> list[float]:
    """The effect keys of a scene in KEY_PATHS order, as floats (booleans 0/1,
    a name NaN: names select compiled variants instead)."""
    out = []
    for path in KEY_PATHS:
        v = key_value(scene, path)
        out.append(float(v) if isinstance(v, (bool, int, float)) else float("nan"))
    return out


def effect_keys() -> dict[str, Key]:
    """Every effect key by dotted path."""
    return {k.path: k for e in EFFECTS for k in e.keys}


def key_value(scene, path: str):
    """The value of an effect key in a resolved scene, or its default."""
    try:
        return scene.get(path)
    except KeyError:
        return effect_keys()[path].default
