"""The spring-wall piston reference (sphimpact.theory.spring_wall_piston,
docs/METHOD.md §5.5), tested on its own before any SPH run is compared with
it: its energy budget, its fixed-wall limit (the piston model of §5), and
its small-amplitude motion against the linear two-mode solution.

The column is Table 1's R1 geometry (gas 2 m, liquid 8 m, gas 5 m; water,
gamma 1.16, p0 = 300^2/1.16 Pa) on a wall of 100 kg/m^2 (about 13 mm of
steel) on a spring of 1e7 Pa/m."""
from __future__ import annotations

import numpy as np
import pytest

from sphimpact import theory

H1, L, H2, RHO, GAMMA = 2.0, 8.0, 5.0, 1000.0, 1.16
P0 = 300.0 ** 2 / GAMMA
T = np.linspace(0.0, 1.5, 1501)          # two piston periods (first peak at 0.715 s)


def test_energy_is_conserved_and_the_damper_takes_the_rest():
    """E + D = E(0) over 1.5 s, relative to the energy scale rho_l L g H1 =
    157 kJ/m^2: observed 9e-15 (DOP853 at rtol 1e-10 on a smooth motion);
    asserted 1e-10, the solver's tolerance.
    With c = 0, D = 0 exactly; with damping D grows and E falls."""
    scale = RHO * L * 9.81 * H1
    free = theory.spring_wall_piston(T, H1, L, H2, RHO, P0, GAMMA, 100.0, 1e7)
    assert np.all(free.dissipated == 0.0)
    assert np.max(np.abs(free.energy - free.energy[0])) < 1e-10 * scale
    damped = theory.spring_wall_piston(T, H1, L, H2, RHO, P0, GAMMA, 100.0, 1e7, damping=2e4)
    budget = damped.energy + damped.dissipated
    assert np.max(np.abs(budget - budget[0])) < 1e-10 * scale
    assert np.all(np.diff(damped.dissipated) >= 0.0) and damped.dissipated[-1] > 1e-4 * scale
    # the wall is pushed back (s < 0) by the impact's overpressure
    k = np.argmax(free.p_b)
    assert free.s[k] < 0.0 and free.p_b[k] > 2 * P0


def test_stiff_wall_tends_to_the_fixed_wall_piston():
    """A light wall on a stiff spring (wall frequencies sqrt(k/m) = 1e4 and
    3.2e4 rad/s, far above the piston's ~4.5 rad/s) follows the pressure
    quasi-statically, s ~ -(p_b - p0)/k: the gas column is longer by |s|,
    so the trace departs from the fixed-wall piston (theory.piston_bottom_pressure)
    by O(p/(k H1)) -- first order in 1/k: ten times the stiffness, a tenth of
    the departure (observed 2.78e-3 and 2.79e-4 of the peak gauge pressure,
    ratio 9.97; asserted 9-11: the second-order terms and the wall's small
    free oscillation)."""
    fixed = theory.piston_bottom_pressure(T, H1, L, H2, RHO, P0, GAMMA)
    err = []
    for k in (1e8, 1e9):
        sol = theory.spring_wall_piston(T, H1, L, H2, RHO, P0, GAMMA, 1.0, k)
        err.append(np.max(np.abs(sol.p_b - fixed)) / np.max(fixed - P0))
    assert err[1] < 1e-2
    assert 9.0 < err[0] / err[1] < 11.0


def test_small_motion_is_the_linear_two_mode_solution():
    """No gravity, the liquid given 1 mm/s downwards: x, s (displacements
    from rest) against the modal solution of M y'' + K y = 0 built from
    theory.spring_wall_linear_modes' frequencies and numpy's eigenvectors.
    The amplitude is ~1e-4 m on a 2 m column, so the nonlinear terms are
    ~1e-4 of the motion: asserted 1e-3 of the largest displacement."""
    m, k = 100.0, 1e7
    t = np.linspace(0.0, 3.0, 3001)
    sol = theory.spring_wall_piston(t, H1, L, H2, RHO, P0, GAMMA, m, k, g=0.0, u0=-1e-3)
    omega = theory.spring_wall_linear_modes(H1, L, H2, RHO, P0, GAMMA, m, k)
    k1, k2, M = GAMMA * P0 / H1, GAMMA * P0 / H2, RHO * L
    K = np.array([[k1 + k2, -k1], [-k1, k1 + k]])
    Mm = np.diag([M, m])
    lam, vec = np.linalg.eig(np.linalg.solve(Mm, K))
    order = np.argsort(lam)
    lam, vec = lam[order], vec[:, order]
    assert np.allclose(np.sqrt(lam), omega, rtol=1e-12)
    # y(t) = sum_i phi_i a_i sin(w_i t)/w_i with y'(0) = (u0, 0) = sum_i a_i phi_i
    a = np.linalg.solve(vec, np.array([-1e-3, 0.0]))
    y = sum(np.outer(vec[:, i], a[i] * np.sin(omega[i] * t) / omega[i]) for i in range(2))
    amp = np.max(np.abs(y[0]))
    assert amp > 1e-5
    assert np.max(np.abs((sol.X - H1) - y[0])) < 1e-3 * amp
    assert np.max(np.abs(sol.s - y[1])) < 1e-3 * max(np.max(np.abs(y[1])), 1e-12) + 1e-3 * amp


@pytest.mark.parametrize("kw, field", [({"wall_mass": 0.0}, "wall_mass"),
                                       ({"stiffness": -1.0}, "stiffness"),
                                       ({"damping": float("nan")}, "damping")])
def test_bad_parameters_are_refused(kw, field):
    args = dict(wall_mass=100.0, stiffness=1e7)
    args.update(kw)
    with pytest.raises(theory.InputError) as exc:
        theory.spring_wall_piston(T, H1, L, H2, RHO, P0, GAMMA, **args)
    assert exc.value.field == field
