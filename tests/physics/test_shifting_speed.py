"""The local speed scale of the shift (``numerics.shifting_local_speed``,
docs/METHOD.md §3.3; physics/shifting.py shifting_finish): the shift of a
particle scales with U_i = max |u_j| over it and its same-phase neighbours,
instead of the phase's largest speed U_k, so one fast particle shifts only its
own support. Reference: the phase-speed shift of the same state, rescaled by
U_i / U_k particle by particle (the Fickian gradient does not depend on the
speed scale), where neither cap |du| <= U/2 acts."""
from __future__ import annotations

import numpy as np

from sphimpact.config.scene import load_scene
from sphimpact.engine.assembly import Engine
from sphimpact.engine.state import StateLayout
from sphimpact.physics.effects import key_value
from sphimpact.physics.kernels import SUPPORT

DX = 0.05           # 0.5 m of water in a 1 m tank: 10 rows of 20 particles
FAST = 5.0          # m/s, one particle; the others move at <= 0.05 m/s


def _shift(extra):
    """(du, positions, speeds, h, the fast particle) of one RHS of the jittered tank at
    rest with a small random velocity and one fast particle in the bulk."""
    sc = load_scene("tank_at_rest_2d", [f"numerics.dx={DX}", "numerics.shifting=true",
                                        *extra])
    setup = sc.case.build(sc)
    lay = StateLayout(2)
    rng = np.random.default_rng(11)
    n = setup.y.shape[1]
    setup.y[lay.x] += 0.1 * DX * rng.uniform(-1.0, 1.0, (2, n))
    vel = rng.uniform(-0.05, 0.05, (2, n))
    x = setup.y[lay.x]
    fast = np.argmin(np.hypot(x[0] - 0.5, x[1] - 0.25))     # mid-tank, mid-depth
    vel[:, fast] = (FAST, 0.0)
    setup.y[lay.momentum] = setup.y[lay.mass] * vel
    eng = Engine(sc, setup)
    y = setup.y.copy()
    eng.rhs(y)
    order = eng.ws.order[:eng.n]          # the stepper's cell order -> initial index
    du = np.empty((2, n))
    du[:, order] = eng.transport_velocity[:, :eng.n] - eng.u[:, :eng.n]
    h = np.empty(n)
    h[order] = eng.h[:eng.n]
    return du, x, np.hypot(*vel), h, fast


def test_local_speed_rescales_the_phase_shift_particle_by_particle():
    du_k, x, speed, h, fast = _shift([])
    du_i, _, _, _, _ = _shift(["numerics.shifting_local_speed=true"])
    n = speed.size
    # U_i from the velocities, over the same-phase pairs (r < SUPPORT h_ij)
    r = np.hypot(x[0][:, None] - x[0][None, :], x[1][:, None] - x[1][None, :])
    hij = 0.5 * (h[:, None] + h[None, :])
    near = r < SUPPORT * hij
    u_i = np.max(np.where(near, speed[None, :], 0.0), axis=1)
    u_k = speed.max()
    assert u_k == FAST
    mag_k = np.hypot(*du_k)
    mag_i = np.hypot(*du_i)
    # where no cap acts on either shift, du_i = du_k U_i / U_k (the same sum,
    # another scale; relative 1e-12: a few roundings of the same products)
    free = (mag_k < 0.49 * u_k) & (mag_i < 0.49 * u_i) & (mag_k > 0.0)
    assert free.sum() > 0.5 * n
    expect = du_k[:, free] * (u_i[free] / u_k)
    assert np.allclose(du_i[:, free], expect, rtol=1e-12, atol=1e-15 * u_k)
    # the far particles are shifted ~70x less than with the phase scale (their
    # support moves at |u| <= 0.05 sqrt(2) m/s), the fast particle as much
    far = ~near[fast] & free
    assert far.sum() > 0.5 * n
    assert np.all(mag_i[far] <= 0.05 * np.sqrt(2.0) / FAST * mag_k[far] * (1 + 1e-12))
    assert np.array_equal(du_i[:, fast], du_k[:, fast])


def test_the_key_is_off_by_default():
    # every shipped scene keeps the phase scale U_k unless it sets the key
    sc = load_scene("tank_at_rest_2d", ["numerics.shifting=true"])
    assert key_value(sc, "numerics.shifting_local_speed") is False
