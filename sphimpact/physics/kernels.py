"""Wendland C2 smoothing kernel, support radius 2h (docs/METHOD.md §2.1).

    1D: W = 5/(8h)      (1 - q/2)^3 (1.5 q + 1)
    2D: W = 7/(4 pi h^2)(1 - q/2)^4 (2 q + 1)
    3D: W = 21/(16 pi h^3)(1 - q/2)^4 (2 q + 1),      q = r/h in [0, 2]

``kernel_dwdr`` returns -dW/dr >= 0, so that grad_i W_ij = F_ij e_ij with
e_ij = (x_j - x_i)/r_ij the unit vector from i to j.
"""
import math

import numpy as np
from numba import njit

SUPPORT = 2.0  # kernel support radius in units of h


@njit(cache=True)
def kernel_w(r, h, d):
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    if d == 1:
        return 5.0 / (8.0 * h) * t * t * t * (1.5 * q + 1.0)
    if d == 2:
        return 7.0 / (4.0 * math.pi * h * h) * t ** 4 * (2.0 * q + 1.0)
    return 21.0 / (16.0 * math.pi * h * h * h) * t ** 4 * (2.0 * q + 1.0)


@njit(cache=True, inline="always")
def kernel_shape(q, d):
    """W without its normalisation, as a function of q = r/h (0 for q >= 2):
    W(r, h) = kernel_w(0, h, d) kernel_shape(r/h, d), so that a ratio of two
    kernel values of one h is a ratio of shapes (no division by h, no norm)."""
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    if d == 1:
        return t * t * t * (1.5 * q + 1.0)
    t2 = t * t
    return t2 * t2 * (2.0 * q + 1.0)


@njit(cache=True, inline="always")
def kernel_w_ih(r, ih, d):
    """kernel_w(r, h, d) given ih = 1/h (multiplications where kernel_w divides;
    equal to round-off)."""
    if d == 1:
        return (5.0 / 8.0) * ih * kernel_shape(r * ih, d)
    if d == 2:
        return (7.0 / (4.0 * math.pi)) * (ih * ih) * kernel_shape(r * ih, d)
    return (21.0 / (16.0 * math.pi)) * (ih * ih * ih) * kernel_shape(r * ih, d)


@njit(cache=True, inline="always")
def lattice_spacing(omega, d):
    """The spacing omega^(1/d) of a particle of volume omega (a root, not a power, in 2D)."""
    if d == 1:
        return omega
    if d == 2:
        return np.sqrt(omega)
    return omega ** (1.0 / 3.0)


@njit(cache=True)
def kernel_dwdr(r, h, d):
    """-dW/dr (non-negative)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    if d == 1:
        return 15.0 / (8.0 * h * h) * q * t * t
    if d == 2:
        return 35.0 / (4.0 * math.pi * h * h * h) * q * t * t * t
    return 105.0 / (16.0 * math.pi * h ** 4) * q * t * t * t


@njit(cache=True, inline="always")
def kernel_dwdr_ih(r, ih, d):
    """kernel_dwdr(r, h, d) given ih = 1/h (the pair loops' form: multiplications
    where kernel_dwdr divides; equal to round-off)."""
    q = r * ih
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    ih2 = ih * ih
    if d == 1:
        return (15.0 / 8.0) * ih2 * q * t * t
    if d == 2:
        return (35.0 / (4.0 * math.pi)) * (ih2 * ih) * q * t * t * t
    return (105.0 / (16.0 * math.pi)) * (ih2 * ih2) * q * t * t * t


@njit(cache=True)
def kernel_dwdr_pairs(r, h, d):
    """-dW/dr of each pair, r and h arrays of one length (setup code: the
    packing of cases/setup.relax_jumps)."""
    out = np.empty(r.shape[0])
    for k in range(r.shape[0]):
        out[k] = kernel_dwdr(r[k], h[k], d)
    return out
