"""The Bagnold-type pocket model (sphimpact/wave_theory.py, docs/METHOD.md
§5.4) alone: its first integral, its linear frequency against the ODE's own
small oscillations and against the potential's curvature, the effective
mass against the source-near-a-free-surface energy; the trace analysis
(pocket_cycles, wall_impulse) on synthetic traces."""
import math

import numpy as np
import pytest

from sphimpact.wave_theory import (BagnoldPocket, added_mass, half_source_mass, linear_frequency,
                                   pocket_cycles, pocket_pulse, solve_pocket,
                                   wall_impulse)

P0 = 1.2 * 343.0 ** 2 / 1.4
PE = P0 + 1000.0 * 9.81 * 2.5      # the ambient gas plus a 2.5 m head of water


def _pocket(dA=-12.5, p_c=1.435 * P0, A_c=1.87):
    return BagnoldPocket(A_c=A_c, dA_c=dA, p_c=p_c, p_e=PE, M=410.0, gamma=1.4)


def test_energy_is_conserved():
    pk = _pocket()
    sol = solve_pocket(pk, 1.0)
    dA = np.gradient(sol.A, sol.t)
    e = pk.energy(sol.A[1:-1], dA[1:-1])
    # finite-difference A' on 4001 points: 1e-5 relative (the ODE itself: 1e-10)
    assert np.max(np.abs(e / e[0] - 1.0)) < 1e-4
    assert sol.p_max > pk.p_c and 0 < sol.t_max < sol.period


def test_small_oscillations_have_the_linear_frequency():
    Ae = _pocket().equilibrium_area()
    pk = _pocket(dA=1e-4 * Ae, p_c=PE, A_c=Ae)   # at equilibrium, a tiny kick
    w = linear_frequency(pk)
    sol = solve_pocket(pk, 5 * 2 * math.pi / w)
    # amplitude 1e-5 of A_e / period: the nonlinear shift is O(amplitude^2)
    assert sol.period == pytest.approx(2 * math.pi / w, rel=1e-5)


def test_linear_frequency_is_the_potentials_curvature():
    """omega^2 = U''(A_e) / M, U(A) = p A / (gamma - 1) + p_e A, by central
    differences."""
    pk = _pocket()
    Ae = pk.equilibrium_area()
    h = 1e-4 * Ae

    def U(A):
        return float(pk.pressure(A)) * A / (pk.gamma - 1.0) + pk.p_e * A
    curv = (U(Ae + h) - 2 * U(Ae) + U(Ae - h)) / h ** 2
    assert linear_frequency(pk) == pytest.approx(math.sqrt(curv / pk.M), rel=1e-6)


def test_half_source_mass_is_the_flows_energy():
    """M A'^2 / 2 of half_source_mass equals the kinetic energy of the
    half-plane potential flow of a source of strength 2 A' with its image sink
    across the free surface, integrated numerically outside the half disc of
    area A (rho = 1, A' = 1)."""
    D, A = 3.0, 0.8
    q = 2.0     # full-source strength for A' = 1 (the wall halves it)
    R = math.sqrt(2 * A / math.pi)
    r = np.geomspace(R, 400 * D, 3000)
    th = np.linspace(-math.pi / 2, math.pi / 2, 2001)
    rr, tt = np.meshgrid(0.5 * (r[1:] + r[:-1]), 0.5 * (th[1:] + th[:-1]), indexing="ij")
    x, y = rr * np.cos(tt), rr * np.sin(tt)
    inside = y < D
    ux = q / (2 * math.pi) * (x / (x * x + y * y) - x / (x * x + (y - 2 * D) ** 2))
    uy = q / (2 * math.pi) * (y / (x * x + y * y) - (y - 2 * D) / (x * x + (y - 2 * D) ** 2))
    area = rr * np.diff(r)[:, None] * np.diff(th)[None, :]
    T = 0.5 * np.sum(((ux ** 2 + uy ** 2) * area)[inside])
    # the point source's energy outside r = R, against M/2 = ln(2D/R)/(2 pi): the
    # image's field across the small disc adds O((R/2D)^2) (here 1 %)
    assert T == pytest.approx(0.5 * half_source_mass(A, D, 1.0), rel=0.02)


def test_added_mass_of_a_half_annulus():
    """added_mass on a grid: a half-disc pocket of radius R on the wall x = 0,
    liquid out to radius S, gas beyond (phi = 0 at r = S): the exact added mass
    is rho ln(S/R) / pi (radial flow u = A'/(pi r))."""
    R, S, dx = 1.0, 4.0, 0.02
    n = int(round(1.2 * S / dx))
    xc = (np.arange(n) + 0.5) * dx
    yc = (np.arange(2 * n) - n + 0.5) * dx
    X, Y = np.meshgrid(xc, yc, indexing="ij")
    r = np.hypot(X, Y)
    pocket = r < R
    liquid = (r >= R) & (r < S)
    M = added_mass(liquid, pocket, dx, 1000.0)
    # staircase boundaries at dx = R/50 (observed below 1 %)
    assert M == pytest.approx(1000.0 * math.log(S / R) / math.pi, rel=0.02)


def test_pocket_cycles_of_a_synthetic_trace():
    t = np.linspace(0.0, 1.0, 20001)
    p = np.where(t < 0.1, np.nan, 2e5 + 5e4 * np.sin(2 * math.pi * (t - 0.1) / 0.2))
    out = pocket_cycles(t, p)
    assert out["pocket_closed_at"] == pytest.approx(0.1, abs=1e-4)
    assert out["pocket_peaks"] == 5          # 0.9 s of a 0.2 s period
    assert out["pocket_p_max"] == pytest.approx(2.5e5, rel=1e-8)
    assert out["pocket_t_max"] == pytest.approx(0.15, abs=1e-4)
    assert out["pocket_period"] == pytest.approx(0.2, abs=1e-4)
    # the first compression: closure at p0 to the return below p0 half a period
    # later, the integral of a sine's positive half: 5e4 * 0.2 / pi
    pulse = pocket_pulse(t, p, 2e5)
    assert pulse["pocket_pulse_end"] == pytest.approx(0.2, abs=1e-4)
    assert pulse["pocket_impulse"] == pytest.approx(5e4 * 0.2 / math.pi, rel=1e-6)
    assert pocket_pulse(t, np.full_like(t, np.nan), 2e5) == {}


def test_wall_impulse_of_a_uniform_pulse():
    t = np.linspace(0.0, 0.1, 1001)
    z = np.linspace(0.0, 2.0, 9)
    wp = P0 + np.where((t > 0.02) & (t < 0.04), 1e5, 0.0)[None, :] * np.ones((9, 1))
    # 1e5 Pa over 2 m for 20 ms (trapezoids at the edges: one sample, 1e-4 s)
    assert wall_impulse(t, z, wp, P0) == pytest.approx(1e5 * 2.0 * 0.02, rel=0.01)
    # a window: the part of the pulse inside it (0.03-0.05 s: 10 ms of it)
    assert wall_impulse(t, z, wp, P0, 0.03, 0.05) == pytest.approx(1e5 * 2.0 * 0.01, rel=0.02)
