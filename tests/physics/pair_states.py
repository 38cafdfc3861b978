"""Small particle states for the pair-flux tests of the phase-table effects
(test_cavitation.py, test_low_dissipation.py): the gas and liquid constants,
the state packing of evaluate_rhs, a switch set, a liquid particle next to a
wall, and a jittered 2D lattice with random velocities."""
from __future__ import annotations

import numpy as np

from sphimpact.engine.assembly import evaluate_rhs
from sphimpact.engine.stepper import Switches
from sphimpact.physics.fluxes import ACOUSTIC, same_phase_variant

P0 = 1.2 * 343.0 ** 2 / 1.4          # the gas p0 (= K), the liquid's rest pressure
LIQ = dict(rho0=1000.0, c0=300.0, gamma=7.0, p_ref=P0)
GAS = dict(rho0=1.2, c0=343.0, gamma=1.4, p_ref=P0)
ETA_H = 1.5                           # smoothing length factor


def switches(mus=False, rie=ACOUSTIC, walls=False, ren=False):
    """Interface on, the rest as given (van Leer limiter with MUSCL)."""
    return Switches(gravity=0, walls=int(walls), interface=1, muscl=int(mus),
                    renormalization=int(ren), same_variant=same_phase_variant(mus, 1, rie, False),
                    riemann=rie)


def pack(x, omega, m, u):
    """The state rows of evaluate_rhs: x, omega, m, m u."""
    return np.vstack([x, omega[None], m[None], m * u])


def wall_particle_dq(table, u):
    """Momentum rate of one liquid particle (1D, omega = 0.1, at rest density)
    0.06 m from a wall at x = 0 (inward normal +x), moving at u."""
    walls = np.array([[[0.0], [1.0], [0.0]]])      # point, inward normal, wall velocity
    omega = np.array([0.1])
    y = pack(np.array([[0.06]]), omega, LIQ["rho0"] * omega, np.array([[u]]))
    return evaluate_rhs(y, np.array([1], np.int64), table, walls, np.zeros(1), ETA_H,
                        switches(walls=True))[0][3, 0]


def jittered_lattice(seed, gas_beyond=None):
    """A 16 x 16 lattice (dx = 0.1 m, positions jittered by 0.2 dx, volumes by
    10 %), liquid at rest density within 0.1 %, velocities uniform in +-5 m/s;
    particles with x > gas_beyond are gas (phase 0). Returns (y, phase)."""
    rng = np.random.default_rng(seed)
    dx = 0.1
    g = (np.arange(16) + 0.5) * dx
    x = np.array([a.ravel() for a in np.meshgrid(g, g, indexing="ij")])
    x += 0.2 * dx * rng.uniform(-1, 1, x.shape)
    n = x.shape[1]
    phase = np.ones(n, np.int64) if gas_beyond is None else \
        np.where(x[0] > gas_beyond, 0, 1).astype(np.int64)
    omega = dx ** 2 * rng.uniform(0.9, 1.1, n)
    rho = np.where(phase == 1, LIQ["rho0"], GAS["rho0"]) * rng.uniform(0.999, 1.001, n)
    return pack(x, omega, rho * omega, rng.uniform(-5, 5, (2, n))), phase


def assert_conserving_and_inert(y, phase, off, on, inert):
    """With MUSCL and renormalisation: the effect's table ``on`` keeps sum dm
    and sum dq at round-off (1e-13 of sum |.|, as
    tests/engine/test_stage_conservation.py), changes the RHS of ``off`` (the
    table without the effect), and ``inert`` (``on`` with the effect's column
    at its off value) gives bitwise the RHS of ``off``."""
    d = y.shape[0] // 2 - 1
    args = (np.zeros((0, 3, d)), np.zeros(d), ETA_H, switches(mus=True, ren=True))
    dy_on = evaluate_rhs(y, phase, on, *args)[0]
    dy_off = evaluate_rhs(y, phase, off, *args)[0]
    for r in range(d + 1, 2 * d + 2):
        assert abs(dy_on[r].sum()) <= 1e-13 * np.abs(dy_on[r]).sum(), r
    assert np.abs(dy_on[d + 2:] - dy_off[d + 2:]).max() > 1e-3 * np.abs(dy_off[d + 2:]).max()
    assert np.array_equal(evaluate_rhs(y, phase, inert, *args)[0], dy_off)
