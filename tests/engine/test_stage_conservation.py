"""Conservation properties of one right-hand-side evaluation (the stage of
engine/stepper.py), docs/METHOD.md §2.2, §3.1: "Pair terms are antisymmetric, so mass and momentum are
conserved to round-off: test that", and "no mass crosses the interface".

States: random two-phase states on jittered lattices (1D: 80 particles,
2D: 16 x 16), random volumes (+-10 %), velocities of a few m/s, densities
rho0 (1 +- 1 %); gas (rho0 1.2, c0 343, gamma 1.4, p_ref = K_gas) below,
liquid (rho0 1000, c0 1500, gamma 7, p_ref = K_gas) above, and one lone gas
particle inside the liquid (its neighbours are all liquid). No gravity.
Every scheme option set is run: renormalisation on/off x (first order,
MUSCL minmod, MUSCL van Leer) x (acoustic, exact) Riemann solver, with the
interface treatment on.

References: the exact invariants themselves (sum of dm per phase = 0, sum of
dq = 0 without walls), the exact zero mass change of the lone particle, and
the free-stream state (uniform p, at rest, regular lattice, walls: every
fluid particle sees a complete, symmetric lattice of neighbours and mirrors).

Tolerances:
* sum_i dm_i per phase is a sum of +-f pair terms accumulated in different
  orders: its round-off is ~ eps sqrt(n_pairs) relative to sum |dm_i|.
  Asserted 1e-13 relative to sum_i |dm_i| (observed <= 7e-17).
* sum_i dq_i: same argument, asserted 1e-12 relative to sum_i |dq_i|
  (observed <= 7e-17). sum |dq| is not dominated by cancellation here: the
  +-1 % density noise makes the pressure gradients O(1e7 Pa / dx).
* free stream: dq_i is a sum of ~ 2 d (2 h/dx)^d terms of size p dx^(d-1);
  asserted |dq_i| <= 1e-12 p dx^(d-1) (observed <= 2e-15), dm_i and domega_i
  exactly 0 (u* = 0 exactly when p_L = p_R and u_L = u_R = 0).
"""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from sphimpact.physics.eos import phase_table
from sphimpact.physics.fluxes import EXACT, ACOUSTIC, same_phase_variant
from sphimpact.physics.muscl import MINMOD, VANLEER
from sphimpact.engine.assembly import evaluate_rhs
from sphimpact.engine.neighbours import find_pairs
from sphimpact.engine.stepper import Switches

K_GAS = 1.2 * 343.0**2 / 1.4
GAS = dict(rho0=1.2, c0=343.0, gamma=1.4, p_ref=K_GAS)
LIQ = dict(rho0=1000.0, c0=1500.0, gamma=7.0, p_ref=K_GAS)
EOS = phase_table([GAS, LIQ])
RHO0 = np.array([GAS["rho0"], LIQ["rho0"]])
ETA = 1.5
DX = 0.1

# (renormalisation, muscl, limiter, riemann)
SCHEMES = [(ren, mus, lim, rie)
           for ren, (mus, lim), rie in itertools.product(
               (0, 1), ((0, MINMOD), (1, MINMOD), (1, VANLEER)), (ACOUSTIC, EXACT))]
SCHEME_IDS = [f"{'ren' if r else 'plain'}-{['fo', 'mm', 'vl'][m * (1 + l)]}-"
              f"{['acoustic', 'exact'][s]}" for r, m, l, s in SCHEMES]


def switches(ren, mus, lim, rie, walls=False, interface=True):
    """The stepper's switch set of a scheme (no gravity, no shifting)."""
    return Switches(gravity=0, walls=int(walls), interface=int(interface), muscl=int(mus),
                    renormalization=int(ren), shifting=0, wall_motion=0, spring_wall=0,
                    same_variant=same_phase_variant(bool(mus), lim, rie, False), riemann=rie)


def pack(x, omega, m, u):
    d, n = x.shape
    y = np.empty((2 * d + 2, n))
    y[:d] = x
    y[d] = omega
    y[d + 1] = m
    y[d + 2:] = m * u
    return y


def box_walls(d, length, u_wall=None):
    """Walls on every face of [0, length]^d (inward normals)."""
    rows = []
    for a in range(d):
        for side in (0, 1):
            pt = np.zeros(d)
            nrm = np.zeros(d)
            pt[a] = side * length
            nrm[a] = 1.0 if side == 0 else -1.0
            uw = np.zeros(d) if u_wall is None else np.asarray(u_wall[len(rows)], float)
            rows.append([pt, nrm, uw])
    return np.ascontiguousarray(np.array(rows, dtype=float))


def lattice(d, nside, jitter, rng):
    g = (np.arange(nside) + 0.5) * DX
    grids = np.meshgrid(*([g] * d), indexing="ij")
    x = np.array([gg.ravel() for gg in grids], dtype=float)
    if jitter:
        x += jitter * DX * rng.uniform(-1.0, 1.0, x.shape)
    return np.ascontiguousarray(x)


def random_state(d, seed):
    nside = 80 if d == 1 else 16
    rng = np.random.default_rng(seed)
    x = lattice(d, nside, 0.2, rng)
    n = x.shape[1]
    length = nside * DX
    phase = (x[-1] > 0.5 * length).astype(np.int64)       # gas below, liquid above
    # one lone gas particle deep in the liquid (> 2 h_max from the gas region)
    target = np.full(d, 0.5 * length)
    target[-1] = 0.78 * length
    lone = int(np.argmin(((x - target[:, None]) ** 2).sum(axis=0)))
    phase[lone] = 0
    omega = DX ** d * rng.uniform(0.9, 1.1, n)
    rho = RHO0[phase] * rng.uniform(0.99, 1.01, n)
    u = rng.uniform(-3.0, 3.0, (d, n))
    return pack(x, omega, rho * omega, u), phase, lone, length


def call_rhs(y, phase, sw, walls=None, gvec=None):
    d = (y.shape[0] - 2) // 2
    if walls is None:
        walls = np.zeros((0, 3, d))
    if gvec is None:
        gvec = np.zeros(d)
    return evaluate_rhs(y, phase, EOS, walls, gvec, ETA, sw)


@pytest.mark.parametrize("d", [1, 2])
def test_lone_particle_has_only_liquid_neighbours(d):
    """The test state is what the tests below assume."""
    y, phase, lone, _ = random_state(d, 0)
    h = ETA * y[d] ** (1.0 / d)
    pi, pj, *_ = find_pairs(np.ascontiguousarray(y[:d]), h, y.shape[1])
    nb = np.concatenate([pj[pi == lone], pi[pj == lone]])
    assert phase[lone] == 0 and nb.shape[0] >= (3 if d == 1 else 8)
    assert np.all(phase[nb] == 1)
    assert (phase == 0).sum() > 10 and (phase == 1).sum() > 10


def _mass_error(dm, phase, k):
    s = dm[phase == k]
    return abs(s.sum()) / np.abs(s).sum()


@pytest.mark.parametrize("scheme", SCHEMES, ids=SCHEME_IDS)
@pytest.mark.parametrize("d", [1, 2])
def test_mass_per_phase_and_momentum_conserved(d, scheme):
    for seed in (0, 1):
        y, phase, lone, _ = random_state(d, seed)
        y0 = y.copy()
        dy, npairs = call_rhs(y, phase, switches(*scheme))
        assert np.array_equal(y, y0)                  # input untouched
        assert np.isfinite(dy).all() and npairs > 0
        dm = dy[d + 1]
        dq = dy[d + 2:]
        for k in (0, 1):
            assert np.abs(dm[phase == k]).sum() > 0.0
            assert _mass_error(dm, phase, k) < 1e-13, (k, _mass_error(dm, phase, k))
        qerr = np.abs(dq.sum(axis=1)) / np.abs(dq).sum(axis=1)
        assert qerr.max() < 1e-12, qerr
        # no mass crosses the interface: a particle whose neighbours are all of
        # the other phase keeps its mass exactly
        assert dm[lone] == 0.0
        assert np.any(dq[:, lone] != 0.0)            # but it is pushed
        # dx/dt = v0 = u (Lagrangian)
        u = y[d + 2:] / y[d + 1]
        assert np.array_equal(dy[:d], u)


@pytest.mark.parametrize("scheme", SCHEMES, ids=SCHEME_IDS)
@pytest.mark.parametrize("d", [1, 2])
def test_mass_per_phase_conserved_with_walls(d, scheme):
    y, phase, lone, length = random_state(d, 2)
    n = y.shape[1]
    rng = np.random.default_rng(9)
    walls = box_walls(d, length, u_wall=rng.uniform(-1, 1, (2 * d, d)))
    dy, npairs = call_rhs(y, phase, switches(*scheme, walls=True), walls)
    dy_nw, npairs_nw = call_rhs(y, phase, switches(*scheme, walls=False))
    assert npairs > npairs_nw                           # the ghosts do interact
    assert np.isfinite(dy).all()
    dm = dy[d + 1]
    for k in (0, 1):
        assert _mass_error(dm, phase, k) < 1e-13, (k, _mass_error(dm, phase, k))
    assert dm[lone] == 0.0
    # walls exchange momentum, not mass: the walls change dq near the walls
    dq = dy[d + 2:]
    assert np.abs(dq - dy_nw[d + 2:]).max() > 0.0
    assert dy.shape == (2 * d + 2, n)


def test_interface_off_still_conserves():
    """Interface switched off (mixed pairs ignored): still conservative."""
    for d in (1, 2):
        y, phase, lone, _ = random_state(d, 3)
        dy, _ = call_rhs(y, phase, switches(1, 1, VANLEER, EXACT, interface=False))
        dm, dq = dy[d + 1], dy[d + 2:]
        for k in (0, 1):
            assert _mass_error(dm, phase, k) < 1e-13
        assert (np.abs(dq.sum(axis=1)) / np.abs(dq).sum(axis=1)).max() < 1e-12
        assert dm[lone] == 0.0 and np.all(dq[:, lone] == 0.0)   # nothing acts on it


@pytest.mark.parametrize("mixed", [False, True], ids=["same-phase", "two-phase"])
@pytest.mark.parametrize("scheme", SCHEMES, ids=SCHEME_IDS)
def test_two_particles_exact_antisymmetry(scheme, mixed):
    """A single pair: dm_0 = -dm_1 and dq_0 = -dq_1 bitwise."""
    x = np.array([[0.3, 0.42], [0.1, 0.17]])
    phase = np.array([0, 1 if mixed else 0], np.int64)
    omega = np.array([0.011, 0.009])
    rho = RHO0[phase] * np.array([1.004, 0.993])
    u = np.array([[1.5, -2.0], [0.3, 0.8]])
    y = pack(x, omega, rho * omega, u)
    dy, npairs = call_rhs(y, phase, switches(*scheme))
    assert npairs == 1
    d = 2
    assert dy[d + 1, 0] == -dy[d + 1, 1]
    assert np.array_equal(dy[d + 2:, 0], -dy[d + 2:, 1])
    assert np.any(dy[d + 2:] != 0.0)
    if mixed:
        assert dy[d + 1, 0] == 0.0


@pytest.mark.parametrize("scheme", SCHEMES, ids=SCHEME_IDS)
@pytest.mark.parametrize("d,nside", [(1, 40), (2, 12)])
def test_free_stream_with_walls(d, nside, scheme):
    """Uniform pressure at rest on a regular lattice in a closed box, two
    phases at rest (both at p = K_gas): dq = 0, dm = 0 and domega = 0."""
    rng = np.random.default_rng(0)
    x = lattice(d, nside, 0.0, rng)
    n = x.shape[1]
    length = nside * DX
    phase = (x[-1] > 0.5 * length).astype(np.int64)
    omega = np.full(n, DX ** d)
    y = pack(x, omega, RHO0[phase] * omega, np.zeros((d, n)))
    walls = box_walls(d, length)
    dy, npairs = call_rhs(y, phase, switches(*scheme, walls=True), walls)
    p_scale = K_GAS * DX ** (d - 1)
    dq = dy[d + 2:]
    assert np.abs(dq).max() <= 1e-12 * p_scale, np.abs(dq).max() / p_scale
    assert np.all(dy[d + 1] == 0.0)
    assert np.all(dy[d] == 0.0)
    assert np.all(dy[:d] == 0.0)
    # without walls the same state is not in equilibrium (the edges are pushed out)
    dy_nw, _ = call_rhs(y, phase, switches(*scheme, walls=False))
    assert np.abs(dy_nw[d + 2:]).max() > 1e-3 * p_scale


def test_free_stream_with_walls_3d():
    rng = np.random.default_rng(0)
    d, nside = 3, 8
    x = lattice(d, nside, 0.0, rng)
    n = x.shape[1]
    phase = np.zeros(n, np.int64)
    omega = np.full(n, DX ** d)
    y = pack(x, omega, RHO0[phase] * omega, np.zeros((d, n)))
    walls = box_walls(d, nside * DX)
    dy, _ = call_rhs(y, phase, switches(0, 0, MINMOD, ACOUSTIC, walls=True), walls)
    assert np.abs(dy[d + 2:]).max() <= 1e-12 * K_GAS * DX ** (d - 1)


@pytest.mark.parametrize("d", [1, 2])
def test_wall_standoff_slows_the_approach_and_keeps_conservation(d):
    """numerics.wall_standoff (physics/walls.py wall_standoff, docs/METHOD.md
    §3.2) changes only the transport velocity: dx/dt = v0 of the shifted
    state with its approach to each wall scaled by delta / (f dx_i) within
    f dx_i (a numpy reference from the run without the standoff), mass per
    phase still conserved to round-off (the ALE terms follow v0)."""
    y, phase, lone, length = random_state(d, 3)
    rng = np.random.default_rng(4)
    walls = box_walls(d, length, u_wall=rng.uniform(-1, 1, (2 * d, d)))
    # the first rows at every wall approach it at 2 m/s relative to the wall
    for pt, nrm, uw in walls:
        first = nrm @ (y[:d] - pt[:, None]) < DX
        y[d + 2:, first] = y[d + 1, first] * (uw - 2.0 * nrm)[:, None]
    sw = Switches(gravity=0, walls=1, interface=1, muscl=1, renormalization=1, shifting=1,
                  wall_motion=0, spring_wall=0, same_variant=same_phase_variant(True, VANLEER, ACOUSTIC, False),
                  riemann=ACOUSTIC)
    f = 0.9       # (the first rows start 0.3-0.7 dx from the walls: all inside f dx)
    dy0, _ = evaluate_rhs(y, phase, EOS, walls, np.zeros(d), ETA, sw)
    dy1, _ = evaluate_rhs(y, phase, EOS, walls, np.zeros(d), ETA, sw,
                          keys={"numerics.wall_standoff": f})
    ref = dy0[:d].copy()
    x, omega = y[:d], y[d]
    ds = f * omega ** (1.0 / d)
    for w in range(walls.shape[0]):
        pt, nrm, uw = walls[w]
        delta = nrm @ (x - pt[:, None])
        vn = nrm @ (ref - uw[:, None])
        bite = (vn < 0) & (delta < ds)
        scale = np.clip(delta / ds, 0.0, 1.0)
        ref -= np.where(bite, (1.0 - scale) * vn, 0.0)[None, :] * nrm[:, None]
    changed = np.any(ref != dy0[:d], axis=0)
    assert changed.sum() >= (2 if d == 1 else 40)   # the first rows at the walls
    # a few multiply-adds on O(1) velocities
    assert np.max(np.abs(dy1[:d] - ref)) < 1e-13
    for k in (0, 1):
        assert _mass_error(dy1[d + 1], phase, k) < 1e-13
    assert dy1[d + 1][lone] == 0.0
