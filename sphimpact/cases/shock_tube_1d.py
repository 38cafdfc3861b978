"""1D two-phase shock tube (docs/METHOD.md §8.3): two constant states, each its
own phase, meeting at ``geometry.interface``; closed ends (walls) or an open
tube. Reference: the exact barotropic Riemann solution (physics/riemann.py),
:meth:`ShockTube1D.exact_states`."""
from __future__ import annotations

from sphimpact.cases.base import Case
from sphimpact.config.specs import LENGTH, Bool, Num, PhaseRef, err, positive, suggest

SIDES = ("left", "right")


class ShockTube1D(Case):
    kind = "shock_tube_1d"
    dim = 1
    refinable = True
    specs = {
        **{f"{side}.phase": PhaseRef() for side in SIDES},
        **{f"{side}.p": positive("absolute pressure", "Pa") for side in SIDES},
        **{f"{side}.u": Num("m/s") for side in SIDES},
        "geometry.length": LENGTH,
        "geometry.interface": Num("m"),   # 0 < interface < length, checked in check()
        "geometry.walls": Bool(),
    }
    scaled_keys = {f"{side}.{k}": q for side in SIDES
                   for k, q in (("p", "pressure"), ("u", "velocity"))}

    def phases(self, data):
        out = []
        for side in SIDES:
            p = data[side]["phase"]
            if p not in out:
                out.append(p)
        return out

    def check(self, data):
        phases = data["phases"]
        for side in SIDES:
            p = data[side]["phase"]
            if p not in phases:
                raise err(f"{side}.phase", f"no phase named {p!r} in [phases]; defined phases: "
                                           f"{', '.join(phases)}{suggest(p, phases)}")
        length, x0 = data["geometry"]["length"], data["geometry"]["interface"]
        if not (0 < x0 < length):
            raise err("geometry.interface", f"must lie strictly inside the tube, "
                                            f"0 < interface < geometry.length = {length!r} m "
                                            f"(got {x0!r})")
        return [("geometry.interface", x0), ("geometry.length - geometry.interface", length - x0)]

    def has_walls(self, data):
        return bool(data["geometry"]["walls"])

    def wall_names(self, data):
        return ["left", "right"] if data["geometry"]["walls"] else []

    def describe(self, data):
        g = lambda v: f"{v:g}" if isinstance(v, float) else str(v)   # noqa: E731
        return [f"    {side:<9} {data[side]['phase']}, p = {g(data[side]['p'])} Pa, "
                f"u = {g(data[side]['u'])} m/s" for side in SIDES]

    @staticmethod
    def lattice_box(geo):
        """(lo, hi) of the particle lattice: the tube."""
        return (0.0,), (geo["length"],)

    def build(self, scene):
        import numpy as np

        from sphimpact.cases.setup import (Probe, Setup, builder_inputs, densities, pack_state,
                                           scene_lattice)
        g, dx, _, phases, table = builder_inputs(scene)
        xs, omega = scene_lattice(scene, *self.lattice_box(g), table)   # [refine] boxes
        x = xs[0]
        n = len(x)
        left = x < g["interface"]
        phase = np.empty(n, np.int64)
        p = np.empty(n)
        u = np.empty(n)
        for side, sel in (("left", left), ("right", ~left)):
            st = scene.data[side]
            phase[sel] = scene.phases.index(st["phase"])
            p[sel] = st["p"]
            u[sel] = st["u"]
        rho = densities(table, phase, p)
        length = g["length"]
        walls = (np.array([[[0.0], [1.0], [0.0]], [[length], [-1.0], [0.0]]])
                 if g["walls"] else np.zeros((0, 3, 1)))
        probes = [Probe("left_wall", np.array([0.0]), np.array([1.0])),
                  Probe("right_wall", np.array([length]), np.array([-1.0]))]
        gas = [k for k, ph in enumerate(phases) if ph["eos"] == "perfect_gas"]
        p0 = float(table[gas[0], 3]) if gas else float(scene.data["right"]["p"])
        return Setup(pack_state(x[None, :], omega, rho * omega, u[None, :]), phase, table,
                     list(scene.phases), walls, probes,
                     # an open tube (no walls) may expand freely
                     np.array([0.0 if g["walls"] else -np.inf]),
                     np.array([length if g["walls"] else np.inf]),
                     p0, float("nan"), wall_names=self.wall_names(scene.data))

    def exact_states(self, scene):
        """(left, right) state dicts for physics.riemann.riemann_profile, with
        the engine's p_ref rule (cases/setup.resolved_phases)."""
        from sphimpact.cases.setup import resolved_phases
        from sphimpact.physics.riemann import state_from_pressure
        phases = dict(zip(scene.phases, resolved_phases(scene)))
        out = []
        for side in SIDES:
            st = scene.data[side]
            ph = phases[st["phase"]]
            out.append(state_from_pressure(st["p"], ph["rho0"], ph["c0"], ph["gamma"],
                                           ph["p_ref"], u=st["u"]))
        return tuple(out)


CASE = ShockTube1D()
