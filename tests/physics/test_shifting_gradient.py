"""The shift's kernel-gradient sum (physics/shifting.shifting_gradient_same, by
blocks of pairs, docs/METHOD.md §3.3 and §7.4) against the same sum written
pair by pair in NumPy from the kernel's closed form (Wendland C2, the
Monaghan 1994 tensile factor 1 + R (W_ij / W(dx_i, h_ij))^4 with dx_i =
omega_i^(1/d)), in 1D, 2D and 3D, over a pair range that starts inside a block
and ends in a partial one.

Tolerance 1e-12 relative to the largest component: the reference sums the
same terms in another order (np.add.at per component) from the normalised
kernel (the norm cancels in the ratio, up to a few ulp), ~40 terms per
particle of one sign mostly, so ~1e-14 is expected."""
import numpy as np
import pytest

from sphimpact.jit import dim_tag
from sphimpact.physics.shifting import SHIFT_BLOCK, TENSILE_R, shifting_gradient_same

NORM = {1: 5.0 / 8.0, 2: 7.0 / (4.0 * np.pi), 3: 21.0 / (16.0 * np.pi)}


def _w(r, h, d):
    """Wendland C2 (Wendland 1995; 1D: its C2 form), 0 beyond r = 2h."""
    q = r / h
    t = np.clip(1.0 - 0.5 * q, 0.0, None)
    shape = t ** 3 * (1.5 * q + 1.0) if d == 1 else t ** 4 * (2.0 * q + 1.0)
    return NORM[d] / h ** d * shape


@pytest.mark.parametrize("d", [1, 2, 3])
def test_block_sum_equals_the_pair_sum(d):
    rng = np.random.default_rng(d)
    n = 300
    dx = 0.1
    h = 1.3 * dx * (1.0 + 0.1 * rng.standard_normal(n))
    omega = dx ** d * (1.0 + 0.2 * rng.standard_normal(n))
    m = 5 * SHIFT_BLOCK + 17
    pi = np.sort(rng.integers(0, n, m)).astype(np.int64)
    pj = rng.integers(0, n, m).astype(np.int64)
    keep = pi != pj
    pi, pj = pi[keep], pj[keep]
    m = pi.size
    rr = rng.uniform(0.2, 2.1, m) * dx          # some pairs beyond the support: W = 0
    ee = rng.standard_normal((d, m))
    ee /= np.linalg.norm(ee, axis=0)
    ff = rng.uniform(0.0, 50.0, m)              # F = -dW/dr / r stand-in: any weight
    k0, k1 = 23, m - 5
    grad = np.zeros((d, n))
    shifting_gradient_same(np.int64(k0), np.int64(k1), pi, pj, rr, ee, ff, h, omega, grad,
                           dim_tag(d))
    s = slice(k0, k1)
    hij = 0.5 * (h[pi[s]] + h[pj[s]])
    w = _w(rr[s], hij, d)
    fi = 1.0 + TENSILE_R * (w / _w(omega[pi[s]] ** (1.0 / d), hij, d)) ** 4
    fj = 1.0 + TENSILE_R * (w / _w(omega[pj[s]] ** (1.0 / d), hij, d)) ** 4
    ref = np.zeros((d, n))
    for a in range(d):
        gw = ff[s] * ee[a, s]
        np.add.at(ref[a], pi[s], omega[pj[s]] * fi * gw)
        np.add.at(ref[a], pj[s], -omega[pi[s]] * fj * gw)
    assert np.abs(grad - ref).max() <= 1e-12 * np.abs(ref).max()
    assert np.abs(ref).max() > 0
