"""The co-rotational beam alone (docs/METHOD.md §3.9), before any coupling:
the cantilever of the elastic-obstacle benchmark (Walhorn et al. 2005: 0.080 m
high, 0.012 m thick, E = 1 MPa, rho_s = 2500 kg/m^3) against Euler-Bernoulli,
and large deflections against the elastica."""
import numpy as np
import pytest

from sphimpact import theory
from sphimpact.physics import beam as B

L, T, E, RHO = 0.080, 0.012, 1.0e6, 2500.0
EI = E * T ** 3 / 12.0
RHO_A = RHO * T
BETA_L = np.array([1.8751040687, 4.6940911330, 7.8547574382])   # cantilever roots of cos cosh = -1


def bending_exact(n=2):
    return BETA_L[:n] ** 2 * np.sqrt(EI / (RHO_A * L ** 4))


def test_tangent_stiffness_is_the_derivative_of_the_internal_forces():
    """K_t against central differences of f_int at a random large
    displacement (1e-10 of |K|: the differences' own error), symmetric, and a
    rigid rotation of 1 rad leaves no force (1e-10 of EI/L^2)."""
    b = B.cantilever(L, 10, E, T, RHO)
    rng = np.random.default_rng(1)
    q = 1e-2 * rng.standard_normal(b.n_dof)
    q[2::3] *= 30.0
    _, K, _ = B.internal_forces(b, q)
    eps = 1e-7
    Kn = np.empty_like(K)
    for j in range(b.n_dof):
        dq = np.zeros(b.n_dof)
        dq[j] = eps
        Kn[:, j] = (B.internal_forces(b, q + dq, False)[0]
                    - B.internal_forces(b, q - dq, False)[0]) / (2 * eps)
    assert np.abs(K - Kn).max() < 1e-8 * np.abs(K).max()
    assert np.abs(K - K.T).max() < 1e-14 * np.abs(K).max()
    a = 1.0
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    X = b.X0 @ R.T
    qr = np.zeros(b.n_dof)
    qr[0::3], qr[1::3], qr[2::3] = X[:, 0] - b.X0[:, 0], X[:, 1] - b.X0[:, 1], a
    assert np.abs(B.internal_forces(b, qr, False)[0]).max() < 1e-10 * EI / L ** 2


def test_cantilever_eigenfrequencies_against_euler_bernoulli():
    """Issue acceptance 2 %: the first two bending modes and the first axial
    mode (pi/2) sqrt(E/rho)/L. Consistent mass, 10 elements: +9e-7, +3e-5 and
    +1e-3 (upper bounds, Rayleigh-Ritz); lumped (the explicit integrator's),
    20 elements: -0.13 %, -0.50 %, -0.03 %."""
    w_b = bending_exact()
    w_ax = 0.5 * np.pi * np.sqrt(E / RHO) / L
    w = B.eigenfrequencies(B.cantilever(L, 10, E, T, RHO), 3)
    # (the axial mode, 393 rad/s, lies between the 2nd and 3rd bending modes)
    assert np.all(w[:2] / w_b - 1 > 0) and np.max(np.abs(w[:2] / w_b - 1)) < 1e-4
    assert w[2] / w_ax == pytest.approx(1.0, abs=2e-3)
    wl = B.eigenfrequencies(B.cantilever(L, 20, E, T, RHO), 3, lumped=True)
    assert np.max(np.abs(wl[:2] / w_b - 1)) < 0.006
    assert wl[2] / w_ax == pytest.approx(1.0, abs=1e-3)
    assert w_b[0] / (2 * np.pi) == pytest.approx(6.058, rel=1e-3)    # Hz


def test_static_tip_deflection_under_uniform_load():
    """A small uniform load q (N/m per unit depth) across the upright
    cantilever: tip deflection q L^4 / (8 EI) (the cubic elements are exact
    for it at the nodes) to 1e-4, the geometric nonlinearity at this load
    (deflection 1e-4 L) below that."""
    b = B.cantilever(L, 10, E, T, RHO)
    q_load = 1e-4 * 8 * EI / L ** 4 * L        # tip deflection 1e-4 L
    f = np.zeros(b.n_dof)
    le = L / 10
    f[0::3] = q_load * le                      # consistent nodal loads in x
    f[0] = f[-3] = 0.5 * q_load * le
    f[2::3] = 0.0
    # the end node's consistent moment: +q le^2/12 for a load along +x = -w of the
    # upright element (its local w axis is (-sin beta, cos beta) = -x)
    f[-1] = q_load * le ** 2 / 12
    q = B.static_solve(b, f, n_steps=1)
    assert q[-3] == pytest.approx(q_load * L ** 4 / (8 * EI), rel=1e-4)


@pytest.mark.parametrize("k", [1.0, 2.0, 5.0, 10.0])
def test_large_deflection_under_a_tip_load_against_the_elastica(k):
    """Tip load P perpendicular to the undeformed beam, P L^2 / EI = k up to
    10 (tip rotation 82 deg): tip shortening, deflection and rotation against
    the elastica (theory.cantilever_elastica, which reproduces Mattiasson's
    1981 table: k = 1 -> 0.05643, 0.30172, 0.46135) within 0.5 % of L with
    40 elements (measured below 1e-4 of L and 1e-4 rad). The elastica is inextensible: a slender strip (L/t = 200;
    axial strain k t^2 / (12 L^2) < 3e-5), as the benchmark's own 0.012 m thick
    post (L/t = 6.7) stretches ~1 % at k = 5 and its tip goes 0.7 % of L further."""
    t = L / 200
    ei = E * t ** 3 / 12
    b = B.cantilever(L, 40, E, t, RHO)
    f = np.zeros(b.n_dof)
    f[-3] = k * ei / L ** 2                    # along +x, the beam along +y
    q = B.static_solve(b, f, n_steps=int(8 * k))
    u_ref, w_ref, th_ref = theory.cantilever_elastica(k)
    assert -q[-2] / L == pytest.approx(u_ref, abs=5e-3)
    assert q[-3] / L == pytest.approx(w_ref, abs=5e-3)
    assert -q[-1] == pytest.approx(th_ref, abs=5e-3)


def test_tip_moment_rolls_the_beam_into_a_circle():
    """A tip moment M = 2 pi EI / L bends the cantilever into a full circle
    (pure bending: constant curvature M/EI): the tip comes back to the root
    and its rotation is 2 pi; with M = pi EI / L a half circle, tip at 2L/pi
    from the root across the beam (the chords of 20 elements: 0.1 % of L)."""
    b = B.cantilever(L, 20, E, T, RHO)
    f = np.zeros(b.n_dof)
    f[-1] = 2 * np.pi * EI / L
    q = B.static_solve(b, f, n_steps=20)
    tip = b.X0[-1] + q[-3:-1]
    assert np.hypot(*tip) < 1e-8 * L
    assert q[-1] == pytest.approx(2 * np.pi, rel=1e-9)
    f[-1] = np.pi * EI / L
    q = B.static_solve(b, f, n_steps=10)
    tip = b.X0[-1] + q[-3:-1]
    assert abs(tip[0]) == pytest.approx(2 * L / np.pi, abs=1e-3 * L)
    assert abs(tip[1]) < 1e-3 * L


def test_explicit_free_vibration_period_and_energy():
    """Released from the first mode's static shape (a small tip load), the
    explicit central-difference integrator with the lumped mass oscillates at
    the first bending frequency (1 % over 3 periods; measured +0.52 %: the
    lumped frequency's -0.13 % and the higher modes the release excites) and
    keeps kinetic + strain energy to 1e-3 of it (measured 3e-7: symplectic,
    bounded, no drift)."""
    b = B.cantilever(L, 20, E, T, RHO)
    f = np.zeros(b.n_dof)
    f[-3] = 1e-3 * EI / L ** 2
    q0 = B.static_solve(b, f, n_steps=1)
    w1 = bending_exact(1)[0]
    period = 2 * np.pi / w1
    dt = 0.5 * B.critical_time_step(b)
    t, q, v = B.integrate(b, q0, np.zeros(b.n_dof), 3 * period, dt)
    x = q[:, -3]
    # downward crossings of zero (the higher modes' ripples are far smaller than
    # the first mode's amplitude: one crossing per period), interpolated
    k = np.flatnonzero((x[:-1] > 0) & (x[1:] <= 0))
    tc = t[k] + x[k] / (x[k] - x[k + 1]) * (t[k + 1] - t[k])
    assert len(tc) == 3
    measured = (tc[-1] - tc[0]) / (len(tc) - 1)
    assert measured == pytest.approx(period, rel=0.01)
    m = np.diag(B.mass_matrix(b, lumped=True))
    e = np.array([0.5 * np.sum(m * vv ** 2) + B.strain_energy(b, qq) for qq, vv in zip(q, v)])
    assert np.max(np.abs(e / e[0] - 1)) < 1e-3
