"""The engine: assembled per scene from its active effects, then stepped.

    scene --(setups)--> particles --(Engine)--> switches for rhs.py
          --(rhs.stepper)--> steps, probes and diagnostics --> RunResult

The Engine decides which effects are active (scene.implied_effects, minus
``[effects] disable``) and turns them into the stage switches of rhs.py,
which compile into the stepper of that effect set; the stepper runs until the
next snapshot, then Python stores it. The Engine keeps the work arrays and
the Verlet neighbour list between calls.

``simulate`` drives an engine through a small interface (start, dt, record,
warm_up, advance, snapshot, final_filling, finish): the Engine here for one
process, decomposition.DecomposedEngine for one run over several MPI ranks
(the same stage code on each rank's slab and halo).
"""
from __future__ import annotations

import time

import numba
import numpy as np

from . import __version__
from .diagnostics import NON_FINITE, FAILURE_QUANTITY, PROBE_METHOD, record
from .eos import primitives
from .errors import InputError, SimulationFailure
from .fluxes import RIEMANN_SOLVERS, same_phase_variant
from .integrator import INTEGRATORS, table_arrays, time_step
from .muscl import LIMITERS
from .neighbours import dim_tag, empty_neighbour_state
from .result import RunResult
from .rhs import (MODE_ADVANCE, MODE_RHS, N_SWITCHES, SW_GRAVITY, SW_INTERFACE, SW_MUSCL,
                  SW_RENORM, SW_RIEMANN, SW_SAME_VARIANT, SW_SHIFTING, SW_WALLS, WS_FILLMIN, WS_V0,
                  stepper_for, workspace)
from .setups import build
from .shifting import DEFAULT_COEFFICIENT as DEFAULT_SHIFTING


class Engine:
    """The right-hand side of one scene, assembled from its active effects."""

    def __init__(self, scene, setup, allocate=True):
        """``allocate=False``: no particle arrays yet (``allocate`` gives them;
        decomposition.py sizes them per rank)."""
        self.scene = scene
        self.setup = setup
        num = scene.data["numerics"]
        self.effects = list(scene.implied_effects())
        if len(np.unique(setup.phase)) > 1 and "interface" not in self.effects:
            raise InputError("effects.disable",
                             "'interface' cannot be disabled in a scene with two phases")
        if "walls" in self.effects and setup.walls.shape[0] == 0:
            self.effects.remove("walls")
        self.d = setup.dim
        self.eta = float(num["eta"])
        self.cfl = float(num["cfl"])
        self.table = INTEGRATORS[num["integrator"]]
        self.rk_a, self.rk_b = table_arrays(self.table)
        self.grav = float(scene.data["scene"]["gravity"]) if "gravity" in self.effects else 0.0
        self.gvec = np.zeros(self.d)
        self.gvec[-1] = -self.grav     # gravity acts along -x_d (vertical = last axis)
        muscl = "muscl" in self.effects
        riemann = RIEMANN_SOLVERS[num["riemann"]]
        sw = np.zeros(N_SWITCHES, np.int64)
        sw[SW_WALLS] = "walls" in self.effects
        sw[SW_RENORM] = "renormalization" in self.effects
        sw[SW_MUSCL] = muscl
        sw[SW_INTERFACE] = "interface" in self.effects
        sw[SW_GRAVITY] = "gravity" in self.effects
        sw[SW_SAME_VARIANT] = same_phase_variant(muscl, LIMITERS[num["limiter"]], riemann,
                                                 "gravity" in self.effects)
        sw[SW_RIEMANN] = riemann
        sw[SW_SHIFTING] = "shifting" in self.effects
        self.shift = float(num.get("shifting_coefficient", DEFAULT_SHIFTING))
        self.switches = sw
        walls = setup.walls if sw[SW_WALLS] else np.zeros((0, 3, self.d))
        self.walls = np.ascontiguousarray(walls, dtype=float)
        d = self.d
        self.probe_pts = np.array([pr.point for pr in setup.probes], dtype=float).reshape(
            len(setup.probes), d)
        ip = setup.interface_probes
        self.iprobe = np.zeros((len(ip), d))
        for r, (_, pt, k) in enumerate(ip):
            self.iprobe[r, :d - 1] = pt
            self.iprobe[r, d - 1] = k
        self.kernel = stepper_for(sw)          # compiled on first use (or loaded from cache)
        self.dtag = dim_tag(d)                 # compiles the stepper for this dimension
        # diagnostics rows: t, dt, probes, interface probes (height, velocity), mass
        # per phase, kinetic/potential/internal energy, filling ratio
        self.n_col = n_col = 2 + len(setup.probes) + 2 * len(ip) + setup.eos.shape[0] + 4
        self.n_pairs = 0
        self._nobuf = np.zeros((n_col, 1))
        self._nody = np.zeros((2 * d + 2, 0))
        self._noumax = np.zeros(0)
        self._nopden = np.zeros(0)
        self.is_root = True
        if allocate:
            self.allocate(setup.phase)

    def allocate(self, phase):
        """Particle arrays for the particles of ``phase`` (their phase ids):
        primitives, a Verlet list to be built, the stepper's workspace."""
        self.phase = np.ascontiguousarray(phase, dtype=np.int64)
        self.n = n = self.phase.shape[0]
        d = self.d
        self.rho = np.empty(n)
        self.u = np.empty((d, n))
        self.p = np.empty(n)
        self.c = np.empty(n)
        self.h = np.empty(n)
        self.nl = empty_neighbour_state(d, n)  # Verlet list, kept between calls
        sw = self.switches
        self.ws = workspace(d, n, len(self.table.b), self.n_col, bool(sw[SW_RENORM]),
                            bool(sw[SW_MUSCL]), shifting=bool(sw[SW_SHIFTING]))

    def primitives(self, y):
        primitives(y, self.phase, self.setup.eos, self.eta,
                   self.rho, self.u, self.p, self.c, self.h)

    def _call(self, mode, y, t, t_end, t_stop, dt_min, buf, nstep, dy, umax=None):
        su = self.setup
        out = self.kernel(mode, y, t, t_end, t_stop, dt_min, self.cfl, self.grav, self.rk_a,
                          self.rk_b, self.phase, su.eos, self.walls, self.gvec, self.eta,
                          self.probe_pts, self.iprobe, su.domain_lo, su.domain_hi, self.shift,
                          self._noumax if umax is None else umax, numba.get_num_threads(),
                          buf, nstep, self.nl, self.ws, dy, self.dtag)
        self.nl = out[5]
        self.n_pairs = int(out[4])
        return out[:5]

    def rhs(self, y):
        """dY/dt for the packed state y (also sets self.n_pairs and the
        filling ratio of y, ``self.filling_min``)."""
        y = np.ascontiguousarray(y, dtype=float)
        dy = np.empty_like(y)
        self._call(MODE_RHS, y, 0.0, 0.0, 0.0, 0.0, self._nobuf, 0, dy)
        return dy

    @property
    def transport_velocity(self):
        """v0 of the last evaluated state (u + du with shifting, else u)."""
        return self.ws[WS_V0] if self.switches[SW_SHIFTING] else self.u

    @property
    def filling_min(self):
        """min_i of the kernel sum at the last evaluated state (shifting.py)."""
        return float(self.ws[WS_FILLMIN][0])

    @property
    def n_builds(self):
        """How many times the Verlet list has been built."""
        return int(self.nl[4][5])

    def dt(self, y):
        self.primitives(y)
        return time_step(self.h, self.c, self.u, self.u, self.cfl, self.grav)

    def record(self, y, col):
        self.primitives(y)
        su = self.setup
        return record(y, self.phase, su.eos, self.rho, self.p, self.h, self.grav,
                      self.probe_pts, self.iprobe, su.domain_lo, su.domain_hi, col,
                      self._nopden)

    def advance(self, y, t, t_end, t_stop, dt_min, buf, nstep):
        """RK steps until t_stop (see rhs.stepper); returns (t, nstep, status,
        bad_particle, n_pairs)."""
        try:
            return self._call(MODE_ADVANCE, y, t, t_end, t_stop, dt_min, buf, nstep, self._nody)
        except (ZeroDivisionError, ValueError, IndexError, FloatingPointError):
            # a compiled kernel met a degenerate state (e.g. an empty cell grid from
            # non-finite positions): that is an unstable run, not a crash
            return t, nstep, NON_FINITE, -1, 0

    def snapshot(self, y):
        return snapshot_fields(y, self.phase, self.setup.eos, self.eta)

    # -- the driver's interface (``simulate``; decomposition.py has the same) --
    def start(self, y0):
        """The state the driver steps (here y0 itself)."""
        return y0

    def warm_up(self, y, t_end, buf):
        """Compile (or load from the cache) every kernel, without a step."""
        self.advance(y.copy(), 0.0, t_end, 0.0, 0.0, buf.copy(), 0)

    def final_filling(self, y):
        """The filling ratio of the state y."""
        self.rhs(y)
        return self.filling_min

    def finish(self):
        """Attributes of the run from the engine."""
        return {}


def snapshot_fields(y, phase, eos, eta):
    """The stored fields of a snapshot of the packed state y."""
    d = (y.shape[0] - 2) // 2
    n = y.shape[1]
    rho, u, p, c, h = np.empty(n), np.empty((d, n)), np.empty(n), np.empty(n), np.empty(n)
    primitives(y, phase, eos, eta, rho, u, p, c, h)
    snap = {}
    for a, (xn, un) in enumerate(zip(("x", "y", "z"), ("u", "v", "w"))):
        if a < d:
            snap[xn] = y[a].copy()
            snap[un] = u[a]
    snap.update(rho=rho, p=p, mass=y[d + 1].copy(), volume=y[d].copy(), h=h,
                phase=np.asarray(phase).copy())
    return snap


def simulate(scene, progress=None, comm=None) -> RunResult | None:
    """Run one scene to numerics.t_end and return its RunResult.

    ``progress(t, t_end)`` is called about every 1 % of simulated time.
    ``comm``: an MPI communicator of more than one rank decomposes the run over
    its ranks (decomposition.py); the result is returned on its rank 0, None
    on the others. Raises SimulationFailure (with ``.result``, the partial
    RunResult marked failed, on rank 0) when the run goes unstable."""
    setup = build(scene)
    if comm is not None and comm.Get_size() > 1:
        from .decomposition import DecomposedEngine
        engine = DecomposedEngine(scene, setup, comm)
    else:
        engine = Engine(scene, setup)
    t_end = float(scene.data["numerics"]["t_end"])
    snap_every = float(scene.data["output"]["snapshot_every"])
    nprobe = len(setup.probes)
    nphase = setup.eos.shape[0]
    ncol = engine.n_col

    # Compile (or load from the cache) every kernel this scene uses, timed apart.
    t_c = time.perf_counter()
    y = engine.start(setup.y.copy())
    dt0 = engine.dt(y)
    buf = np.empty((ncol, 2))
    buf[:2, 0] = 0.0
    col = np.empty(ncol - 3)
    engine.record(y, col)
    buf[2:-1, 0] = col
    buf[-1, 0] = np.nan
    engine.warm_up(y, t_end, buf)
    compile_time = time.perf_counter() - t_c

    t_w = time.perf_counter()
    col0 = buf[:, 0].copy()
    cap = int(1.1 * t_end / dt0) + 64
    buf = np.empty((ncol, cap))
    buf[:, 0] = col0
    snaps, snap_t = [engine.snapshot(y)], [0.0]
    t, nstep, status, bad, npairs = 0.0, 0, 0, -1, 0
    k_snap = 1
    report_every = 0.01 * t_end
    next_report = report_every
    while t < t_end * (1.0 - 1e-12):
        t_stop = min(k_snap * snap_every, next_report)
        t, nstep, status, bad, npairs = engine.advance(y, t, t_end, t_stop, 1e-6 * dt0, buf, nstep)
        if status:
            break
        if nstep + 1 >= buf.shape[1]:
            buf = np.concatenate((buf, np.empty_like(buf)), axis=1)
        if t >= k_snap * snap_every * (1.0 - 1e-12) or t >= t_end * (1.0 - 1e-12):
            snaps.append(engine.snapshot(y))
            snap_t.append(t)
            while k_snap * snap_every <= t * (1.0 + 1e-12):
                k_snap += 1
        if t >= next_report * (1.0 - 1e-12):
            if progress is not None:
                progress(t, t_end)
            while next_report <= t * (1.0 + 1e-12):
                next_report += report_every
    wall = time.perf_counter() - t_w
    if status and snap_t[-1] != t:
        snaps.append(engine.snapshot(y))
        snap_t.append(t)

    buf = buf[:, :nstep + 1]
    if not status:
        buf[-1, nstep] = engine.final_filling(y)   # the filling ratio of the final state
    extra = engine.finish()
    if not engine.is_root:
        if status:
            raise SimulationFailure(t, int(bad), FAILURE_QUANTITY[status], "")
        return None
    nip = len(setup.interface_probes)
    i_ip = 2 + nprobe
    i_m = i_ip + 2 * nip
    num = scene.data["numerics"]
    result = RunResult(
        scene_toml=scene.to_toml(), scene=scene.data, dim=engine.d, effects=engine.effects,
        phase_names=setup.phase_names, probe_names=[pr.name for pr in setup.probes],
        probe_method=PROBE_METHOD, time=buf[0].copy(), dt=buf[1].copy(),
        probe_pressure=buf[2:2 + nprobe].copy(),
        phase_mass=buf[i_m:i_m + nphase].copy(),
        kinetic_energy=buf[i_m + nphase].copy(),
        potential_energy=buf[i_m + nphase + 1].copy(),
        internal_energy=buf[i_m + nphase + 2].copy(),
        filling_min=buf[-1].copy(),
        interface_names=[name for name, _, _ in setup.interface_probes],
        interface_phase=[setup.phase_names[k] for _, _, k in setup.interface_probes],
        interface_height=buf[i_ip:i_m:2].copy(),
        interface_velocity=buf[i_ip + 1:i_m:2].copy(),
        snapshot_time=np.array(snap_t),
        snapshots={k: np.stack([s[k] for s in snaps]) for k in snaps[0]},
        p0=setup.p0, impact_number=setup.impact_number,
        scale=float(scene.data["scene"].get("scale", 1.0)),
        scaling_law=str(scene.data["scene"].get("scaling_law", "none")),
        n_particles=setup.y.shape[1], n_steps=nstep, wall_time_s=wall, compile_time_s=compile_time,
        extra_attrs={"n_pairs": int(npairs), "integrator": num["integrator"],
                     "riemann": num["riemann"], "code_version": __version__, **extra},
    )
    if status:
        result.status = "failed"
        exc = SimulationFailure(t, int(bad), FAILURE_QUANTITY[status], "")
        result.failure = str(exc)
        exc.result = result
        raise exc
    return result
