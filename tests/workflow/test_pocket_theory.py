"""The 2D Rayleigh-Plesset pocket model on its own (sphimpact/pocket_theory.py,
docs/METHOD.md §5.2): its first integral, its linear frequency against an
independent computation and two limits, its scaling with density; the
linear shape-mode equation against exact solutions."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sphimpact.pocket_theory import (Pocket, cycle_amplification, energy, equilibrium_radius,
                                     linear_frequency, pocket_shape_mode, shape_mode, solve)

P0 = 1.2 * 343.0 ** 2 / 1.4                  # air of the scene: rho0 c0^2 / gamma
DEFAULT = Pocket(R0=1.0, S0=5.0, area_tank=20.0 ** 2, rho=1000.0, p_pocket=2 * P0, p0=P0,
                 gamma=1.4)


def test_energy_is_conserved_over_several_periods():
    sol = solve(DEFAULT, 3.0, n=4001)
    E = energy(DEFAULT, sol.R, sol.Rdot)
    # DOP853 at rtol 1e-11: the drift is round-off of the integrator
    assert np.ptp(E) / E[0] < 1e-10
    # the pocket expands below p0 and recompresses back to R0 (periodic)
    assert sol.R.max() == pytest.approx(sol.R_max, rel=1e-6)
    assert sol.p_min < P0 < DEFAULT.p_pocket
    assert sol.R.min() == pytest.approx(DEFAULT.R0, rel=1e-6)
    # both turning points at rest with the same energy
    assert energy(DEFAULT, sol.R_max, 0.0) == pytest.approx(energy(DEFAULT, 1.0, 0.0), rel=1e-11)


def test_default_figures_quoted_in_the_method_document():
    sol = solve(DEFAULT, 1.2)
    w = linear_frequency(DEFAULT)
    assert equilibrium_radius(DEFAULT) == pytest.approx(1.27693, abs=1e-5)
    assert w == pytest.approx(11.351, abs=1e-3)
    assert sol.period == pytest.approx(0.5556, abs=1e-4)
    assert sol.R_max == pytest.approx(1.5936, abs=1e-4)
    assert sol.p_min / P0 == pytest.approx(0.5425, abs=1e-4)


def small(pk: Pocket, eps: float) -> Pocket:
    """The same problem started eps (relative) off its equilibrium: the pocket
    pressure that puts R_e at ~R0 (1 - eps/(2 gamma))."""
    Re = equilibrium_radius(pk)
    pe = float(pk.p_gas(Re))
    # same geometry, pocket and outer gas both at the equilibrium pressure of R0,
    # then the pocket pressure raised by eps
    return Pocket(pk.R0, pk.S0, pk.area_tank, pk.rho, pe * (1 + eps), pe, pk.gamma)


def test_small_amplitude_period_is_the_linear_one():
    pk = small(DEFAULT, 1e-5)
    sol = solve(pk, 1.0)
    # amplitude 1e-5: the nonlinear period shift is O(eps^2)
    assert sol.period == pytest.approx(2 * math.pi / linear_frequency(pk), rel=1e-6)


def test_linear_frequency_from_the_potential_curvature():
    """omega^2 = U''(X_e) / (2 pi rho f(X_e)) with U the gases' internal energy
    (energy() at rest) differentiated numerically: independent of the closed formula."""
    for pk in (DEFAULT, Pocket(0.5, 1.0, 10.0, 800.0, 3e5, 1e5, 1.16)):
        Xe = 0.5 * equilibrium_radius(pk) ** 2
        dX = 1e-4 * Xe

        def U(X):
            return float(energy(pk, math.sqrt(2 * X), 0.0))
        U2 = (U(Xe + dX) - 2 * U(Xe) + U(Xe - dX)) / dX ** 2
        Re = math.sqrt(2 * Xe)
        f = math.log(float(pk.S(Re)) / Re)
        # central difference: O(dX^2) = 1e-8 relative, plus round-off of U/dX^2
        assert math.sqrt(U2 / (2 * math.pi * pk.rho * f)) == pytest.approx(
            linear_frequency(pk), rel=1e-5)


def test_open_reservoir_limit_is_minnaert_like():
    pk = Pocket(1.0, 5.0, 1e12, 1000.0, 2 * P0, P0, 1.4)
    Re = equilibrium_radius(pk)
    assert Re == pytest.approx(2.0 ** (1 / 2.8), rel=1e-9)     # p_g(R_e) = p0
    S = math.sqrt(Re ** 2 + 24.0)
    w2 = 2 * 1.4 * P0 / (1000.0 * Re ** 2 * math.log(S / Re))
    assert linear_frequency(pk) == pytest.approx(math.sqrt(w2), rel=1e-9)


def test_period_scales_as_sqrt_density():
    heavy = Pocket(1.0, 5.0, 400.0, 4000.0, 2 * P0, P0, 1.4)
    assert solve(heavy, 2.4).period == pytest.approx(2 * solve(DEFAULT, 1.2).period, rel=1e-7)


def test_bad_problems_are_refused():
    with pytest.raises(ValueError):
        Pocket(5.0, 1.0, 400.0, 1000.0, 2e5, 1e5, 1.4)
    with pytest.raises(ValueError):
        Pocket(1.0, 12.0, 400.0, 1000.0, 2e5, 1e5, 1.4)   # annulus larger than the tank


# ---- shape stability: a'' + 2 (R'/R) a' - (n - 1) (R''/R) a = 0 (METHOD §5.2)

@pytest.mark.parametrize("n", [2, 4, 8])
def test_shape_mode_on_an_exponential_expansion_is_exact(n):
    # R = R0 exp(lam t): R'/R = lam, R''/R = lam^2, so a = c1 e^(s1 t) + c2 e^(s2 t)
    # with s = lam (-1 +- sqrt(n)); a(0) = 1, a'(0) = 0
    lam, R0 = 3.0, 1.0
    mode = shape_mode(n, 1.0, lambda t: (R0 * math.exp(lam * t), lam * R0 * math.exp(lam * t),
                                         lam * lam * R0 * math.exp(lam * t)))
    s1, s2 = lam * (-1 + math.sqrt(n)), lam * (-1 - math.sqrt(n))
    c1, c2 = -s2 / (s1 - s2), s1 / (s1 - s2)
    exact = c1 * np.exp(s1 * mode.t) + c2 * np.exp(s2 * mode.t)
    # DOP853 at rtol 1e-10 over a growth of up to e^(3 (sqrt 8 - 1)) = 240
    np.testing.assert_allclose(mode.a, exact, rtol=1e-8)


def test_shape_mode_on_a_power_law_collapse_is_exact():
    # R = R0 (1 - t/tau)^k, k > 1: a collapse decelerated to rest (R'' > 0, as at
    # the end of a recompression, growing modes): with T = 1 - t/tau the
    # equation is Euler's, T^2 a_TT + 2k T a_T - (n - 1) k (k - 1) a = 0, a = sum c T^sigma
    k, tau, n = 1.5, 1.0, 4
    def radius(t):
        T = 1 - t / tau
        return T ** k, -k / tau * T ** (k - 1), k * (k - 1) / tau ** 2 * T ** (k - 2)
    mode = shape_mode(n, 0.9, radius)
    b, c = 2 * k - 1, -(n - 1) * k * (k - 1)           # sigma^2 + b sigma + c = 0
    s1, s2 = (-b + math.sqrt(b * b - 4 * c)) / 2, (-b - math.sqrt(b * b - 4 * c)) / 2
    # a(0) = 1, a'(0) = 0 (d/dt = -1/tau d/dT at T = 1)
    c1, c2 = -s2 / (s1 - s2), s1 / (s1 - s2)
    T = 1 - mode.t / tau
    np.testing.assert_allclose(mode.a, c1 * T ** s1 + c2 * T ** s2, rtol=1e-8)


def test_translation_mode_stays_put_along_the_pocket_motion():
    # n = 1 is a rigid displacement of the circle: a'' + 2 (R'/R) a' = 0 keeps a = 1
    mode = pocket_shape_mode(DEFAULT, 1, 1.5)
    np.testing.assert_allclose(mode.a, 1.0, atol=1e-9)
    # the co-integrated R(t) is the model's (DOP853, both at rtol 1e-11)
    sol = solve(DEFAULT, 1.5, n=mode.t.size)
    np.testing.assert_allclose(mode.R, sol.R, rtol=1e-8)


def test_shape_amplification_figures_quoted_in_the_method_document():
    # growth per cycle of a mode seeded at rest (METHOD §5.2, §8.5): bounded at
    # 1.1 p0 for the lattice's lowest mode, parametric growth at 2 and 10 p0
    def amp(pressure, n):
        pk = Pocket(R0=1.0, S0=5.0, area_tank=400.0, rho=1000.0, p_pocket=pressure * P0, p0=P0,
                    gamma=1.4)
        T = solve(pk, 3.0).period
        return cycle_amplification(pocket_shape_mode(pk, n, 3 * T), T)
    g11 = amp(1.1, 4)
    assert max(g11) < 1.3
    g2 = amp(2.0, 8)
    assert g2 == pytest.approx([16.004, 511.26, 16348], rel=1e-4)
    g10 = amp(10.0, 8)
    assert g10 == pytest.approx([70.47, 9930.9, 1.3996e6], rel=1e-4)


def test_outer_surface_mode_on_an_exponential_expansion_is_exact():
    # liquid inside: b'' + 2 lam b' + (n + 1) lam^2 b = 0 for S = S0 e^(lam t): a damped
    # oscillation, s = lam (-1 +- i sqrt n): b = e^(-lam t) (cos wt + (lam/w) sin wt)
    lam, n = 2.0, 8
    mode = shape_mode(n, 1.0, lambda t: (5 * math.exp(lam * t), 5 * lam * math.exp(lam * t),
                                         5 * lam * lam * math.exp(lam * t)), surface="outer")
    w = lam * math.sqrt(n)
    exact = np.exp(-lam * mode.t) * (np.cos(w * mode.t) + lam / w * np.sin(w * mode.t))
    np.testing.assert_allclose(mode.a, exact, atol=1e-9)


def test_outer_surface_grows_where_the_disc_is_braked():
    # S = S0 (1 + t/tau)^k, 0 < k < 1: S'' < 0 (an expansion braked), Euler's equation
    # T^2 b_TT + 2k T b_T + (n + 1) k (k - 1) b = 0 with T = 1 + t/tau: growing roots
    k, tau, n = 0.5, 0.2, 8
    mode = shape_mode(n, 1.0, lambda t: ((1 + t / tau) ** k, k / tau * (1 + t / tau) ** (k - 1),
                                         k * (k - 1) / tau ** 2 * (1 + t / tau) ** (k - 2)),
                      surface="outer")
    b, c = 2 * k - 1, (n + 1) * k * (k - 1)
    s1, s2 = (-b + math.sqrt(b * b - 4 * c)) / 2, (-b - math.sqrt(b * b - 4 * c)) / 2
    c1, c2 = -s2 / (s1 - s2), s1 / (s1 - s2)
    T = 1 + mode.t / tau
    np.testing.assert_allclose(mode.a, c1 * T ** s1 + c2 * T ** s2, rtol=1e-8)
    assert mode.a[-1] > 2.0
    # along the pocket's motion: the outer surface's radius is S = sqrt(R^2 + B)
    m = pocket_shape_mode(DEFAULT, 8, 0.6, surface="outer")
    np.testing.assert_allclose(m.R, np.sqrt(solve(DEFAULT, 0.6, n=m.t.size).R ** 2 + DEFAULT.B),
                               rtol=1e-8)
    with pytest.raises(ValueError):
        pocket_shape_mode(DEFAULT, 8, 0.6, surface="inner")
