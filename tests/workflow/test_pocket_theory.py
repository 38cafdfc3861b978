"""The 2D Rayleigh-Plesset pocket model on its own (sphimpact/pocket_theory.py,
docs/METHOD.md §5.2): its first integral, its linear frequency against an
independent computation and two limits, its scaling with density."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sphimpact.pocket_theory import Pocket, energy, equilibrium_radius, linear_frequency, solve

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
