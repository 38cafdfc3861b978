"""The engine of one scene, assembled from its active effects.

    scene --(case.build)--> Setup --(Engine)--> switches, parameters, arrays
          --(stepper)--> steps, probes and diagnostics

Everything here follows from the effect registry (physics/effects.py): the
active effects are the scene's rules minus ``[effects] disable``; the
switch set (one field per effect, engine/stepper.Switches) selects the
compiled stepper; the work arrays are the base ones plus the active effects'
(engine/state.workspace); the diagnostics rows add the active effects'
columns. The Engine keeps the arrays, the Verlet list and the stepper's
control block between calls.

The driver interface (engine/driver.simulate): ``start``, ``dt``,
``record_start``, ``warm_up``, ``advance``, ``snapshot``, ``final_void``,
``finish``, ``t``, ``step``, ``pairs`` — the same for one process (Engine)
and for one run over MPI ranks (parallel/decomposition.DecomposedEngine,
which drives the same compiled stepper through its sync points).
"""
from __future__ import annotations

import numba
import numpy as np

from sphimpact.engine.diagnostics import (INTERRUPTED, NON_FINITE, diagnostic_rows, n_record,
                                          record)
from sphimpact.engine.integrator import INTEGRATORS, table_arrays
from sphimpact.engine.neighbours import expire
from sphimpact.engine.state import (StateLayout, control, empty_neighbour_list, primitives,
                                    workspace)
from sphimpact.engine.stepper import (MODE_ADVANCE, MODE_DT, MODE_RHS, ST, SW, WL, WM, WP,
                                      Params,
                                      Switches, stepper)
from sphimpact.errors import InputError
from sphimpact.jit import dim_tag
from sphimpact.physics.effects import (EFFECTS, KEY_PATHS, effect, key_index, key_value,
                                      key_values)
from sphimpact.physics.fluxes import RIEMANN_SOLVERS, same_phase_variant
from sphimpact.physics.muscl import LIMITERS
from sphimpact.physics.spring_wall import (engine_spring, probes_with_spring, record_spring,
                                           spring_block, walls_with_spring)
from sphimpact.physics.structure import empty_structure, engine_structure, record_structure
from sphimpact.physics.wall_panel import engine_panel, panel_block, record_panel
from sphimpact.physics.wall_motion import (axis_wall, displaced_measure, domain_measure,
                                           engine_motion, probes_at, record_motion,
                                           wall_motion_block)

#: What a compiled kernel raises on a degenerate state (e.g. an empty cell grid
#: from non-finite positions): an unstable run, not a crash.
DEGENERATE = (ZeroDivisionError, ValueError, IndexError, FloatingPointError)


def active_effects(scene, setup) -> list[str]:
    """The effects of a scene (its rules minus ``[effects] disable``), checked
    against the setup: an effect that cannot be disabled where it is implied
    is an input error; walls without wall planes drop out."""
    active = list(scene.implied_effects())
    disabled = set(scene.data.get("effects", {}).get("disable", []))
    for e in EFFECTS:
        if e.required and e.name in disabled and e.implied(scene):
            raise InputError("effects.disable",
                             f"'{e.name}' cannot be disabled in {e.required}")
    if "walls" in active and setup.walls.shape[0] == 0:
        active.remove("walls")
    if "wall_motion" in active and "walls" not in active:
        raise InputError("wall_motion.law", "a moving wall needs the walls effect: remove "
                                            "'walls' from effects.disable or set law = \"none\"")
    if "wall_panel" in active and "walls" not in active:
        raise InputError("panel.wall", "an elastic wall panel needs the walls effect: remove "
                                       "'walls' from effects.disable or the [panel] table")
    if "spring_wall" in active and "walls" not in active:
        raise InputError("wall.name", "a spring-mounted wall needs the walls effect: remove "
                                      "'walls' from effects.disable or the [wall] table")
    return active


def switches_for(scene, effects) -> Switches:
    """The compiled switch set of an effect set and the scene's scheme options."""
    num = scene.data["numerics"]
    riemann = RIEMANN_SOLVERS[num["riemann"]]
    muscl = "muscl" in effects
    limiter = LIMITERS[key_value(scene, "numerics.limiter")]
    return Switches(**{e.name: int(e.name in effects) for e in EFFECTS if e.switch},
                    same_variant=same_phase_variant(muscl, limiter, riemann,
                                                    "gravity" in effects),
                    riemann=riemann)


class Engine:
    """The right-hand side and stepper of one scene, assembled from its
    active effects (one process; parallel/decomposition.py wraps it per rank)."""

    def __init__(self, scene, setup, allocate=True, sync=False):
        """``allocate=False``: no particle arrays yet (``allocate`` gives them;
        parallel/decomposition.py sizes them per rank). ``sync``: the stepper
        returns at its MPI sync points (engine/stepper.py)."""
        self.scene = scene
        self.setup = setup
        self.sync = bool(sync)
        num = scene.data["numerics"]
        self.effects = active_effects(scene, setup)
        self.d = d = setup.dim
        self.layout = StateLayout(d)
        self.eta = float(num["eta"])
        self.cfl = float(num["cfl"])
        self.table = INTEGRATORS[num["integrator"]]
        rk_a, rk_b = table_arrays(self.table)
        self.grav = float(scene.data["scene"]["gravity"]) if "gravity" in self.effects else 0.0
        gvec = np.zeros(d)
        gvec[-1] = -self.grav     # gravity acts along -x_d (vertical = last axis)
        self.switches = switches_for(scene, self.effects)
        # C_s of the Fickian shift; 0 when only the wall standoff uses the
        # transport-velocity block (numerics.shifting = false: v0 = u, then limited)
        self.shift = (float(key_value(scene, "numerics.shifting_coefficient"))
                      if key_value(scene, "numerics.shifting") else 0.0)
        walls = setup.walls if self.switches.walls else np.zeros((0, 3, d))
        probe_pts = np.array([pr.point for pr in setup.probes], dtype=float).reshape(
            len(setup.probes), d)
        ip = setup.interface_probes
        iprobe = np.zeros((len(ip), d))
        for r, (_, pt, k) in enumerate(ip):
            iprobe[r, :d - 1] = pt
            iprobe[r, d - 1] = k
        self.columns = [col for name in self.effects for col in effect(name).columns]
        self.rows = diagnostic_rows(len(setup.probes), len(ip), setup.eos.shape[0],
                                    len(self.columns))
        effect_rows = np.full(len(EFFECTS), -1, np.int64)
        row = self.rows.effect
        for k, e in enumerate(EFFECTS):
            if e.name in self.effects and e.columns:
                effect_rows[k] = row
                row += len(e.columns)
        self.n_col = self.rows.n
        walls = np.ascontiguousarray(walls, dtype=float)
        motion, lo, hi = engine_motion(scene, setup, "wall_motion" in self.effects, walls,
                                       probe_pts, setup.domain_lo, setup.domain_hi)
        spring, lo, hi = engine_spring(scene, setup, "spring_wall" in self.effects, walls,
                                       probe_pts, len(rk_b), lo, hi)
        structure = engine_structure(scene, setup, "structure" in self.effects, len(rk_b),
                                     self.eta)
        panel = engine_panel(scene, setup, "wall_panel" in self.effects, len(rk_b))
        eos = np.array(setup.eos, dtype=float)
        for e in EFFECTS:               # phase-table effects that are off: inert columns
            if e.phase_column is not None and e.name not in self.effects:
                eos[:, e.phase_column[0]] = e.phase_column[1]
        self.params = Params(self.cfl, self.grav, self.eta, self.shift, rk_a, rk_b, eos,
                             walls, gvec,
                             probe_pts, iprobe, lo, hi, 1, self.rows, dim_tag(d),
                             np.array(key_values(scene), dtype=float), effect_rows, motion,
                             spring, structure, panel)
        self.kernel = stepper(self.switches)   # compiled on first use (or loaded from cache)
        self.n_pairs = 0
        self._nody = np.zeros((self.layout.n_rows, 0))
        self._nobuf = np.zeros((self.rows.n, 1))
        self.is_root = True
        if allocate:
            self.allocate(setup.phase)

    def allocate(self, phase):
        """Particle arrays for the particles of ``phase`` (their phase ids):
        a Verlet list to be built, the work arrays, the control block."""
        self.phase = np.array(phase, dtype=np.int64)   # (a copy: the stepper re-sorts it)
        self.n = n = self.phase.shape[0]
        d = self.d
        self.nl = empty_neighbour_list(d, n)  # Verlet list, kept between calls
        self.ws = workspace(d, n, len(self.table.b), n_record(self.rows), self.setup.eos.shape[0],
                            len(self.setup.probes), self.effects, numba.get_num_threads(),
                            partial_probes=self.sync)
        t_end = float(self.scene.data["numerics"]["t_end"])
        old = getattr(self, "ctl", None)
        self.ctl = control(t_end, n, self.sync)
        if old is not None:            # a re-allocation keeps the time and step
            for name in ("t", "dt", "dt_min", "step", "pairs"):
                getattr(self.ctl, name)[0] = getattr(old, name)[0]

    # -- compiled calls ------------------------------------------------------
    def call(self, mode, y, buf, dy):
        """One stepper call; returns what the driver must do (engine/stepper.py).
        Raises what the compiled code raises on a degenerate state (DEGENERATE)."""
        par = self.params._replace(nthr=numba.get_num_threads())
        need, self.nl = self.kernel(mode, self.ctl, y, self.phase, par, self.nl, self.ws, buf, dy)
        self.n_pairs = int(self.ctl.pairs[0])
        return need

    def primitives(self, y):
        ws = self.ws
        primitives(y, self.phase, self.params.eos, self.eta, ws.rho, ws.u, ws.p, ws.c, ws.h)

    def rhs(self, y):
        """dY/dt for the packed state y (also sets self.n_pairs and the
        filling ratio of y, ``self.filling_min``)."""
        y = np.ascontiguousarray(y, dtype=float)
        dy = np.empty_like(y)
        self.call(MODE_RHS, y, self._nobuf, dy)
        return dy

    @property
    def u(self):
        return self.ws.u

    @property
    def h(self):
        return self.ws.h

    @property
    def transport_velocity(self):
        """v0 of the last evaluated state (u + du with shifting, else u)."""
        return self.ws.v0s if self.switches.shifting else self.ws.u

    @property
    def filling_min(self):
        """min_i of the kernel sum at the last evaluated state (physics/shifting.py)."""
        return float(self.ws.fillmin[0])

    @property
    def n_builds(self):
        """How many times the Verlet list has been built."""
        return int(self.nl.builds[0])

    def local_dt(self, y):
        """The time step of the state y over the owned particles (the
        stepper's rule, engine/stepper.py MODE_DT), the control block kept."""
        saved = self.ctl.dt[0]
        self.call(MODE_DT, y, self._nobuf, self._nody)
        dt, self.ctl.dt[0] = float(self.ctl.dt[0]), saved
        return dt

    def record_into(self, y, n, col, pden):
        """record() of the particles [0, n) of y at the time self.t (primitives
        computed here)."""
        self.primitives(y)
        p = self.params
        pts = p.probe_pts
        if self.switches.wall_motion:
            probes_at(p.motion, p.probe_pts, p.walls, self.t)
            pts = p.motion.probes_now
        if self.switches.spring_wall:
            walls_with_spring(p.spring, p.walls, p.spring.y)
            probes_with_spring(p.spring, p.probe_pts, p.walls)
            pts = p.spring.probes_now
        out = record(y, n, self.phase, p.eos, self.ws.rho, self.ws.p, self.ws.h, self.grav,
                     pts, p.iprobe, p.lo, p.hi, col, pden)
        # the effects' columns, when col holds them (rows probe .. fill - 1)
        if self.switches.walls and col.shape[0] > p.effect_rows[WL] - self.rows.probe:
            col[p.effect_rows[WL] - self.rows.probe] = 0.0
        if self.switches.wall_motion and col.shape[0] > p.effect_rows[WM] + 1 - self.rows.probe:
            record_motion(p.motion, self.t, col, p.effect_rows[WM] - self.rows.probe)
        if self.switches.spring_wall and col.shape[0] > p.effect_rows[SW] + 4 - self.rows.probe:
            record_spring(p.spring, col, p.effect_rows[SW] - self.rows.probe)
        if self.switches.structure and col.shape[0] > p.effect_rows[ST] + 6 - self.rows.probe:
            record_structure(p.structure, col, p.effect_rows[ST] - self.rows.probe)
        if self.switches.wall_panel and col.shape[0] > p.effect_rows[WP] + 4 - self.rows.probe:
            record_panel(p.panel, col, p.effect_rows[WP] - self.rows.probe)
        return out

    def domain_measure(self, times, buf=None):
        """Length/area/volume of the fluid domain at ``times`` (the moving or
        spring-mounted wall displaced; the latter's displacement is read from
        the diagnostics buffer ``buf``, one column per time): the reference of
        the void fraction."""
        if self.switches.spring_wall and buf is not None:
            _, axis = axis_wall(self.setup, key_value(self.scene, "wall.name"), "wall.name")
            return displaced_measure(self.setup, axis, buf[self.params.effect_rows[SW]])
        return domain_measure(self.scene, self.setup, times)

    # -- the driver's interface -------------------------------------------------
    @property
    def t(self):
        return float(self.ctl.t[0])

    @property
    def step(self):
        return int(self.ctl.step[0])

    @property
    def pairs(self):
        """Interacting pairs at the last stage."""
        return self.n_pairs

    def start(self, y0):
        """The state the driver steps (here y0 itself)."""
        return y0

    def dt(self, y):
        """The time step of the state y."""
        return self.local_dt(y)

    def record_start(self, y, buf):
        """Column 0 of buf: the probes and diagnostics of the initial state (an
        effect's columns are NaN unless recorded here, as walls' and
        wall_motion's are)."""
        rows = self.rows
        col = np.full(n_record(rows), np.nan)
        self.record_into(y, self.n, col, np.zeros(0))
        buf[rows.t, 0] = 0.0
        buf[rows.dt, 0] = 0.0
        buf[rows.probe:rows.fill, 0] = col
        buf[rows.fill, 0] = np.nan
        buf[rows.void, 0] = np.nan
        buf[rows.fill_bulk, 0] = np.nan

    def warm_up(self, y, buf):
        """Compile (or load from the cache) the stepper, without a step."""
        ctl = self.ctl
        saved = [a.copy() for a in ctl]
        ctl.t_stop[0] = 0.0
        try:
            self.call(MODE_ADVANCE, y.copy(), buf.copy(), self._nody)
        except DEGENERATE:
            pass
        for a, v in zip(ctl, saved):
            a[:] = v

    def advance(self, y, t_stop, dt_min, buf, budget=2**62, interrupted=None):
        """RK steps until t_stop, at most ``budget`` of them (engine/stepper.py
        MODE_ADVANCE); returns (status, bad particle). ``interrupted()``: the
        user asked to stop (checked after the call: INTERRUPTED)."""
        self.ctl.t_stop[0] = t_stop
        self.ctl.dt_min[0] = dt_min
        self.ctl.budget[0] = budget
        try:
            self.call(MODE_ADVANCE, y, buf, self._nody)
        except DEGENERATE:
            return NON_FINITE, -1
        status, bad = int(self.ctl.status[0]), int(self.ctl.bad[0])
        if bad >= 0:
            bad = int(self.ws.order[bad])      # the particle's initial index
        if status == 0 and interrupted is not None and interrupted():
            return INTERRUPTED, -1
        return status, bad

    def snapshot(self, y):
        """The fields of the state y, each particle at its initial index (the
        stepper stores them in cell order: ws.order)."""
        snap = snapshot_fields(y, self.phase, self.params.eos, self.eta)
        order = self.ws.order
        for k, v in snap.items():
            out = np.empty_like(v)
            out[order] = v
            snap[k] = out
        return snap

    def particles(self, y):
        """(initial indices, positions (d, n), volumes, phase ids) of the
        particles of the state y (every particle: one process)."""
        return (self.ws.order.copy(), y[:self.d].copy(), y[self.layout.omega].copy(),
                self.phase.copy())

    def set_phase(self, ids, k):
        """Give the particles of initial indices ``ids`` the phase id k (a
        marker relabelling between phases of the same EOS, e.g. the gas a wave
        entraps). The Verlet list, whose pair classes depend on the phases, is
        rebuilt at the next stage."""
        self.phase[np.isin(self.ws.order, ids)] = k
        expire(self.nl)

    def final_void(self, y):
        """(min filling ratio, void-flagged particles, min filling ratio away
        from walls and the interface) of the state y."""
        self.rhs(y)
        return self.filling_min, float(self.ws.void_count[0]), float(self.ws.fillbulk[0])

    def finish(self):
        """Attributes of the run from the engine."""
        return {}


def evaluate_rhs(y, phase, eos, walls, gvec, eta, sw: Switches, shift=2.0, compiled=False,
                 keys=None):
    """dY/dt of the packed state y for any switch set, with a fresh neighbour
    search; returns (dy, n_pairs). By default the stepper's code runs as
    Python around its compiled pieces (``stepper(sw).py_func``), so that every
    effect set can be evaluated without compiling a stepper for it (tests);
    ``compiled=True`` runs the compiled stepper. ``keys``: effect keys' values
    by dotted path (the others NaN: off)."""
    y = np.ascontiguousarray(y, dtype=float)
    lay = StateLayout.from_rows(y.shape[0])
    d, n = lay.d, y.shape[1]
    eos = np.ascontiguousarray(eos, dtype=float)
    effects = [e.name for e in EFFECTS if e.switch and getattr(sw, e.name)]
    rows = diagnostic_rows(0, 0, eos.shape[0])
    ws = workspace(d, n, 1, n_record(rows), eos.shape[0], 0, effects, numba.get_num_threads())
    key_array = np.full(len(KEY_PATHS), np.nan)
    for path, value in (keys or {}).items():
        key_array[key_index(path)] = float(value)
    par = Params(1.0, float(-gvec[-1]) if len(gvec) else 0.0, float(eta), float(shift),
                 np.zeros((1, 1)), np.ones(1), eos, np.ascontiguousarray(walls, dtype=float),
                 np.ascontiguousarray(gvec, dtype=float), np.zeros((0, d)), np.zeros((0, d)),
                 np.full(d, -np.inf), np.full(d, np.inf), numba.get_num_threads(), rows,
                 dim_tag(d), key_array, np.full(len(EFFECTS), -1, np.int64),
                 wall_motion_block(np.ascontiguousarray(walls, dtype=float), np.zeros((0, d)),
                                   None, None),
                 spring_block(np.ascontiguousarray(walls, dtype=float), np.zeros((0, d)), 1),
                 empty_structure(), panel_block(None, 0, 0, 0, 0, 0, 0, 0, 0))
    kernel = stepper(sw) if compiled else stepper(sw).py_func
    dy = np.empty_like(y)
    ctl = control(0.0, n)
    kernel(MODE_RHS, ctl, y, np.ascontiguousarray(phase, dtype=np.int64), par,
           empty_neighbour_list(d, n), ws, np.zeros((rows.n, 1)), dy)
    return dy, int(ctl.pairs[0])


def snapshot_fields(y, phase, eos, eta):
    """The stored fields of a snapshot of the packed state y."""
    lay = StateLayout.from_rows(y.shape[0])
    d = lay.d
    n = y.shape[1]
    rho, u, p, c, h = np.empty(n), np.empty((d, n)), np.empty(n), np.empty(n), np.empty(n)
    primitives(y, phase, eos, eta, rho, u, p, c, h)
    snap = {}
    for a, (xn, un) in enumerate(zip(("x", "y", "z"), ("u", "v", "w"))):
        if a < d:
            snap[xn] = y[a].copy()
            snap[un] = u[a]
    snap.update(rho=rho, p=p, mass=y[lay.mass].copy(), volume=y[lay.omega].copy(), h=h,
                phase=np.asarray(phase).copy())
    return snap
