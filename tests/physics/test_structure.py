"""The elastic structure's compiled pieces (physics/structure.py, docs/METHOD.md
§3.10), alone: the compiled beam against physics/beam.py, the boundary
particles' kinematics and the virtual work of their loads, the structure
under the stepper's RK4 against its eigenfrequency, and one fluid-structure
pair set conserving momentum."""
import numpy as np
import pytest

from sphimpact.engine.integrator import INTEGRATORS, table_arrays
from sphimpact.engine.rk import rk_update, stage_state
from sphimpact.physics import beam as B
from sphimpact.physics import structure as S
from sphimpact.physics.eos import phase_table

L, T, E, RHO = 0.080, 0.012, 1.0e6, 2500.0     # the Walhorn et al. (2005) obstacle
DX = 0.00365


def block(n_el=8, n_stages=4):
    b = B.cantilever(L, n_el, E, T, RHO, root=(0.298, 0.0))
    return b, S.structure_block(b, T, DX, 1.5, n_stages, 0.012, below=0.011)


def random_state(b, seed=1, amp=0.01):
    rng = np.random.default_rng(seed)
    y = np.zeros((3, b.n_dof))
    y[S.Q] = amp * rng.standard_normal(b.n_dof)
    y[S.V] = rng.standard_normal(b.n_dof)
    y[:2, :3] = 0.0                 # the clamped root
    return y


def test_compiled_beam_equals_the_reference_beam():
    """Internal forces and strain energy at a large random displacement equal
    physics/beam.py's (validated alone, tests/physics/test_beam.py) to
    round-off (1e-13 relative: the same operations in another order)."""
    b, st = block()
    y = random_state(b)
    f = np.zeros(b.n_dof)
    S.internal_forces(st, y[S.Q], f)
    f_ref, _, _ = B.internal_forces(b, y[S.Q], tangent=False)
    assert np.abs(f - f_ref).max() < 1e-13 * np.abs(f_ref).max()
    assert S.strain_energy_compiled(st, y[S.Q]) == pytest.approx(B.strain_energy(b, y[S.Q]),
                                                                 rel=1e-13)


def test_boundary_particles_fill_the_section_and_move_with_the_nodes():
    """At rest the particles tile the section [x0, x0 + t] x [-below, L] (area
    = sum of volumes to round-off); their velocities are the time derivative
    of their positions (central differences, 1e-7 of the largest: the
    differences' own error); a rigid rotation of the whole beam rotates them
    rigidly (distances kept to 1e-12; the rotation is not admissible for the
    clamped root, but the placement does not read the constraints)."""
    b, st = block()
    y0 = np.zeros((3, b.n_dof))
    S.place_particles(st, y0)
    assert st.xb[0].min() > 0.292 and st.xb[0].max() < 0.304
    assert st.xb[1].min() > -0.011 - 1e-12 and st.xb[1].max() < L
    assert st.bomega.sum() == pytest.approx(T * (L + 3 * (L / round(L / DX))), rel=1e-12)
    y = random_state(b)
    S.place_particles(st, y)
    u0 = st.ub.copy()
    eps = 1e-6
    yp, ym = y.copy(), y.copy()
    yp[S.Q] += eps * y[S.V]
    ym[S.Q] -= eps * y[S.V]
    S.place_particles(st, yp)
    xp = st.xb.copy()
    S.place_particles(st, ym)
    assert np.abs((xp - st.xb) / (2 * eps) - u0).max() < 1e-7 * np.abs(u0).max()
    # a rigid rotation by 0.7 rad about the root
    a = 0.7
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    Xr = (b.X0 - b.X0[0]) @ R.T + b.X0[0]
    yr = np.zeros((3, b.n_dof))
    yr[S.Q, 0::3], yr[S.Q, 1::3], yr[S.Q, 2::3] = (Xr - b.X0).T[0], (Xr - b.X0).T[1], a
    S.place_particles(st, y0)
    rest = st.xb.copy()
    S.place_particles(st, yr)       # (the root node turned too: a rigid motion)
    turned = st.xb
    d_rest = np.linalg.norm(rest[:, :, None] - rest[:, None, :], axis=0)
    d_turn = np.linalg.norm(turned[:, :, None] - turned[:, None, :], axis=0)
    assert np.abs(d_rest - d_turn).max() < 1e-12


def test_nodal_loads_do_the_work_of_the_particle_forces():
    """Virtual work: the nodal loads of random particle forces, dotted with
    the nodal velocities, equal sum_b F_b . u_b (the power the fluid puts in)
    to round-off (1e-13): no energy made or lost in the transfer."""
    b, st = block()
    y = random_state(b, seed=3)
    S.place_particles(st, y)
    rng = np.random.default_rng(4)
    st.fb[:] = rng.standard_normal(st.fb.shape)
    st.total[2] = np.sum(st.fb * st.ub)
    out = np.zeros_like(y)
    S.structure_derivative(st, y, out)
    assert np.dot(st.fnode, y[S.V]) == pytest.approx(st.total[2], rel=1e-13)
    assert out[S.WORK, 0] == st.total[2]
    assert np.all(out[S.V, :3] == 0.0)          # the clamped root does not move


def test_structure_alone_under_rk4_oscillates_at_its_eigenfrequency():
    """The free cantilever released from its first mode's static shape under
    the stepper's RK4 at the time step limit: its tip oscillates at the first
    eigenfrequency of the lumped beam (within 0.5 %: the period read from
    zero crossings of 6 periods at this step), and its energy does not rise
    (RK4 is dissipative at (omega dt)^6; decays below 1e-3 over 6 periods)."""
    b, st = block()
    a, bb = table_arrays(INTEGRATORS["rk4"])
    w1 = B.eigenfrequencies(b, 1, lumped=True)[0]
    load = np.zeros(b.n_dof)
    load[-3] = 0.05                          # a small tip load: the static shape
    st.y[S.Q] = B.static_solve(b, load, n_steps=1)
    dt = st.coef[S.DT_LIMIT]
    n = int(np.ceil(6 * 2 * np.pi / w1 / dt))
    tip = np.empty(n)
    e = np.empty(n)
    for k in range(n):
        for s in range(bb.shape[0]):
            ys = st.y
            if s > 0:
                stage_state(st.y, st.ks, a, s, dt, st.ystage)
                ys = st.ystage
            st.fb[:] = 0.0
            st.total[:] = 0.0
            S.structure_derivative(st, ys, st.ks[s])
        rk_update(st.y, st.ks, bb, dt)
        tip[k] = st.y[S.Q, -3]
        col = np.zeros(7)
        S.record_structure(st, col, 0)
        e[k] = col[5] + col[6]
    up = np.flatnonzero((tip[:-1] < 0) & (tip[1:] >= 0))
    period = (up[-1] - up[0]) * dt / (len(up) - 1)
    assert 2 * np.pi / period / w1 == pytest.approx(1.0, abs=5e-3)
    assert np.all(np.diff(e) <= 1e-12 * e[0])
    assert e[-1] / e[0] > 1 - 1e-3


def test_fluid_structure_pairs_conserve_momentum():
    """Random fluid particles around the obstacle: the momentum the pairs give
    the fluid plus the force on the structure is zero to round-off, and the
    structure's total force is the sum of its particles'."""
    b, st = block()
    rng = np.random.default_rng(5)
    n = 400
    x = np.empty((2, n))
    x[0] = rng.uniform(0.27, 0.326, n)
    x[1] = rng.uniform(0.0, 0.1, n)
    keep = (x[0] < 0.2915) | (x[0] > 0.3045) | (x[1] > L + 0.0005)
    x = x[:, keep]
    n = x.shape[1]
    y = random_state(b, seed=6, amp=1e-3)
    S.place_particles(st, y)
    S.list_pairs(st, x, n, 0.012)
    eos = phase_table([dict(eos="tait", rho0=1000.0, c0=24.0, gamma=7.0, p_ref=0.0)])
    rho = 1000.0 + rng.uniform(-5, 5, n)
    u = rng.standard_normal((2, n))
    p = rng.uniform(0, 3000, n)
    c = np.full(n, 24.0)
    h = np.full(n, 1.5 * DX)
    omega = np.full(n, DX * DX)
    dq = np.zeros((2, n))
    domega = np.zeros(n)
    npair = S.structure_pairs(st, x, omega, rho, u, p, c, h, u, np.zeros(n, np.int64), eos,
                              np.array([0.0, -9.81]), domega, dq, True, n)
    assert npair > 100
    scale = np.abs(st.fb).sum()
    assert np.abs(dq.sum(axis=1) + st.total[:2]).max() < 1e-13 * scale
    assert np.abs(st.fb.sum(axis=1) - st.total[:2]).max() < 1e-13 * scale
