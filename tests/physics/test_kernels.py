"""Tests of sphimpact.kernels (Wendland C2, support 2h; docs/METHOD.md §2.1).

Independent references: the normalisation integral int W dV = 1 computed by
scipy.integrate.quad in radial form (1D: 2 int_0^2h W dr, 2D: int 2 pi r W dr,
3D: int 4 pi r^2 W dr), and -dW/dr compared with a central finite difference
of W itself (not of the closed-form derivative).

Tolerances:
* normalisation 1e-12: W is a polynomial on [0, 2h], quad (Gauss-Kronrod 21)
  integrates it essentially exactly; epsabs/epsrel 1e-13 requested.
* finite difference: central difference with step dr = 1e-5 h has truncation
  error ~ dr^2/6 |W'''| ~ 1e-11 (relative to max |W'|) and round-off error
  ~ eps |W| / dr ~ 2e-11 (relative); 1e-8 of max|W'| leaves a wide margin.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from sphimpact.physics.kernels import SUPPORT, kernel_dwdr, kernel_w

DIMS = (1, 2, 3)
HS = (0.013, 0.5, 1.0, 7.3)


def _measure(r, d):
    """Surface of the sphere of radius r in d dimensions (1D: the two points)."""
    return {1: 2.0, 2: 2.0 * math.pi * r, 3: 4.0 * math.pi * r * r}[d]


def test_support_is_two():
    assert SUPPORT == 2.0


@pytest.mark.parametrize("d", DIMS)
@pytest.mark.parametrize("h", HS)
def test_normalisation(d, h):
    val, err = quad(lambda r: _measure(r, d) * kernel_w(r, h, d), 0.0, 2.0 * h,
                    epsabs=1e-13, epsrel=1e-13, limit=200)
    assert abs(val - 1.0) < 1e-12, (d, h, val, err)


@pytest.mark.parametrize("d", DIMS)
@pytest.mark.parametrize("h", HS)
def test_derivative_matches_finite_difference(d, h):
    rs = np.linspace(0.0, 2.0 * h, 401)[1:-1]          # interior of the support
    dr = 1e-5 * h
    fd = np.array([-(kernel_w(r + dr, h, d) - kernel_w(r - dr, h, d)) / (2 * dr) for r in rs])
    an = np.array([kernel_dwdr(r, h, d) for r in rs])
    scale = np.abs(an).max()
    assert np.abs(fd - an).max() < 1e-8 * scale, (d, h, np.abs(fd - an).max() / scale)
    # -dW/dr >= 0 (W decreasing): the sign convention grad_i W_ij = F e_ij
    assert (an >= 0.0).all()
    assert kernel_dwdr(0.0, h, d) == 0.0                # smooth at the origin


@pytest.mark.parametrize("d", DIMS)
def test_closed_forms(d):
    """W against the documented closed forms (kernels.py docstring).

    Compared at 1e-14 of W(0): (q h)/h differs from q by an ulp, which the
    cancellation in 1 - q/2 amplifies near the edge of the support."""
    h = 0.7
    for q in np.linspace(0.0, 1.999, 37):
        t = 1.0 - q / 2
        ref = {1: 5 / (8 * h) * t**3 * (1.5 * q + 1),
               2: 7 / (4 * math.pi * h**2) * t**4 * (2 * q + 1),
               3: 21 / (16 * math.pi * h**3) * t**4 * (2 * q + 1)}[d]
        assert abs(kernel_w(q * h, h, d) - ref) <= 1e-14 * kernel_w(0.0, h, d)


@pytest.mark.parametrize("d", DIMS)
@pytest.mark.parametrize("h", HS)
def test_compact_support_and_positivity(d, h):
    # vanish at and beyond q = 2
    for q in (2.0, 2.0 + 1e-12, 2.5, 3.0, 10.0, 1e6):
        assert kernel_w(q * h, h, d) == 0.0
        assert kernel_dwdr(q * h, h, d) == 0.0
    # positive strictly inside, and continuous (-> 0) at the edge
    qs = np.linspace(0.0, 2.0, 2001)[:-1]
    w = np.array([kernel_w(q * h, h, d) for q in qs])
    assert (w > 0.0).all()
    assert (np.diff(w) < 0.0).all()                      # monotone decreasing
    w0 = kernel_w(0.0, h, d)
    assert kernel_w((2.0 - 1e-4) * h, h, d) < 1e-10 * w0  # (1-q/2)^3: C2 edge
    assert kernel_dwdr((2.0 - 1e-4) * h, h, d) * h < 1e-6 * w0


@pytest.mark.parametrize("d", DIMS)
def test_the_pair_loops_forms_equal_the_closed_forms(d):
    """kernel_shape (W without its norm), kernel_w_ih and kernel_dwdr_ih (W and
    -dW/dr from 1/h), the forms the shifting, the kernel sums and the pair geometry use (no division by h), equal
    W / W(0) and kernel_dwdr to round-off: 2e-15 of the largest value (q = r/h
    differs by an ulp between r/h and r (1/h), and t = 1 - q/2 amplifies it
    relative to t near the support's edge, so the bound is on the scale of the
    function, as the finite-difference test's); lattice_spacing is omega^(1/d)."""
    from sphimpact.physics.kernels import (kernel_dwdr_ih, kernel_shape, kernel_w_ih,
                                           lattice_spacing)
    for h in HS:
        rs = np.linspace(0.0, 2.1 * h, 43)
        w0 = kernel_w(0.0, h, d)
        fmax = max(kernel_dwdr(r, h, d) for r in rs)
        for r in rs:
            assert kernel_shape(r / h, d) * w0 == pytest.approx(kernel_w(r, h, d),
                                                                 abs=2e-15 * w0)
            assert kernel_dwdr_ih(r, 1.0 / h, d) == pytest.approx(kernel_dwdr(r, h, d),
                                                                  abs=2e-15 * fmax)
            assert kernel_w_ih(r, 1.0 / h, d) == pytest.approx(kernel_w(r, h, d), abs=2e-15 * w0)
    for om in (1e-6, 0.01, 0.37, 8.0):
        assert lattice_spacing(om, d) == pytest.approx(om ** (1.0 / d), rel=2.3e-16)
