"""The same-phase loop's vector path (physics/fluxes.py ``_vector_block``,
docs/METHOD.md §7.4) against the general path alone (``same_phase_loop(...,
vector=False)``): the same operations in the same order, so the rates must be
equal bit for bit, not to a tolerance.

The pair arrays are synthetic (2D, two phases, a Tait liquid with a
cavitation floor and a perfect gas with a mass-ratio limit of 3), so that every
kind of block occurs: smooth single-phase blocks (the vector path), blocks
whose pairs belong to both phases, blocks with a pair beyond the mass-ratio
limit, pressure jumps beyond the EOS series' range (the power), a particle
on the cavitation floor, and van Leer slopes whose product underflows (the
guarded two divisions of van_leer_pair, which the vector path calls as well).
``_vector_block`` is also called alone on such blocks: it must take the smooth
ones, refuse those the general path must compute without writing a rate, and
equal the general path on the others."""
import numpy as np
import pytest

from sphimpact.jit import dim_tag
from sphimpact.physics import fluxes as F
from sphimpact.physics.eos import (C0, GAMMA, PREF, RHO0, density_sound_constants, eos_density,
                                   eos_pressure, eos_sound_speed, phase_table)
from sphimpact.physics.muscl import MINMOD, VANLEER

P0 = 1.0e5
TABLE = phase_table([dict(rho0=1000.0, c0=60.0, gamma=7.0, p_ref=P0, p_cavitation=2339.0,
                          dissipation_limiter=5.0),
                     dict(rho0=1.2, c0=343.0, gamma=1.4, p_ref=1.2 * 343.0 ** 2 / 1.4,
                          max_mass_ratio=3.0)])
D = 2
BLOCK = F.BLOCK


def _state(rough, seed=0):
    """Particles in runs of one phase (so that most blocks of pairs, sorted by
    i, hold one phase and some hold two), each i paired with up to 10 j of its
    phase. ``rough``: besides the smooth states, pressure jumps, a particle on
    the cavitation floor, mass ratios beyond the gas's limit, underflowing
    slopes."""
    rng = np.random.default_rng(seed)
    n = 900
    phase = np.repeat(np.arange(n // 45) % 2, 45).astype(np.int64)
    rho = np.empty(n)
    for ph in (0, 1):
        e = TABLE[ph]
        sel = phase == ph
        rho[sel] = e[RHO0] * (1.0 + 2e-3 * rng.standard_normal(sel.sum()))
    omega = 1e-2 * (1.0 + 0.1 * rng.standard_normal(n))
    u = rng.standard_normal((D, n))
    v0 = u + 0.05 * rng.standard_normal((D, n))
    grad = rng.standard_normal((n, 1 + D, D))
    grad[:, 0, :] *= 2e3                            # pressure gradients, Pa/m
    if rough:
        liq = np.flatnonzero(phase == 0)
        gas = np.flatnonzero(phase == 1)
        rho[liq[::17]] *= 1.02                      # jumps beyond the series' range
        omega[gas[::23]] *= 4.0                     # beyond the mass-ratio limit 3
        u[:, liq[5::29]] = 0.0                      # slopes whose product underflows
        grad[liq[5::29], 1:, :] = 1e-160
        u[:, liq[6::29]] = 1e-160
        grad[liq[6::29], 1:, :] = 1e-160
    p = np.empty(n)
    c = np.empty(n)
    for q in range(n):
        e = TABLE[phase[q]]
        p[q] = eos_pressure(rho[q], e[RHO0], e[C0], e[GAMMA], e[PREF])
        c[q] = eos_sound_speed(rho[q], e[RHO0], e[C0], e[GAMMA])
    if rough:
        f = np.flatnonzero(phase == 0)[40]          # on the floor, stretched below it
        e = TABLE[0]
        p[f] = 2339.0
        rho[f] = 0.999 * eos_density(p[f], e[RHO0], e[C0], e[GAMMA], e[PREF])
    pi, pj = [], []
    for i in range(n):
        js = np.flatnonzero(phase == phase[i])
        js = js[(js > i) & (js < i + 60)]
        for j in js[:10]:
            pi.append(i)
            pj.append(j)
    pi = np.array(pi, dtype=np.int64)
    pj = np.array(pj, dtype=np.int64)
    m = pi.size
    th = rng.uniform(0, 2 * np.pi, m)
    ee = np.array([np.cos(th), np.sin(th)])
    rr = rng.uniform(0.05, 0.15, m)
    av = ee * rng.uniform(0.5, 1.5, m) * 1e3 + 50.0 * rng.standard_normal((D, m))
    return dict(pi=pi, pj=pj, rr=rr, ee=ee, av=av, omega=omega, rho=rho, u=u, p=p, c=c, v0=v0,
                phase=phase, grad=grad)


def _rates(loop, s, k0=0, k1=None):
    n = s["p"].size
    dm = np.zeros(n)
    domega = np.zeros(n)
    dq = np.zeros((D, n))
    k1 = s["pi"].size if k1 is None else k1
    loop(np.int64(k0), np.int64(k1), s["pi"], s["pj"], s["rr"], s["ee"], s["av"], s["omega"],
         s["rho"], s["u"], s["p"], s["c"], s["v0"], s["phase"], TABLE, s["grad"],
         np.array([0.0, -9.81]), dm, domega, dq, dim_tag(D))
    return dm, domega, dq


VARIANTS = {"vl": (VANLEER, F.same_vl_ac), "mm": (MINMOD, F.same_mm_ac)}


@pytest.mark.parametrize("rough", [False, True], ids=["smooth", "rough"])
@pytest.mark.parametrize("name", list(VARIANTS))
def test_vector_path_equals_the_general_path_bitwise(name, rough):
    limiter, fast = VARIANTS[name]
    ref = F.same_phase_loop(True, limiter, F.ACOUSTIC, False, vector=False)
    s = _state(rough)
    for a, b in zip(_rates(fast, s), _rates(ref, s)):
        assert np.array_equal(a, b), np.abs(a - b).max()
    # and not trivially: the rates are not zero, and the rough state differs
    assert np.abs(_rates(ref, s)[0]).max() > 0


def _block(s, kb, limiter=VANLEER):
    """_vector_block alone on the block of pairs from kb: (taken, rates)."""
    n = s["p"].size
    nb = min(BLOCK, s["pi"].size - kb)
    dm = np.zeros(n)
    domega = np.zeros(n)
    dq = np.zeros((D, n))
    kk, _, bs = density_sound_constants(TABLE)
    ok = F._vector_block(
        np.int64(kb), np.int64(nb), s["pi"], s["pj"], s["rr"], s["ee"], s["av"], s["omega"],
        s["rho"], s["u"], s["p"], s["c"], s["v0"], s["phase"], TABLE, s["grad"], kk, bs,
        F.vector_rows(dim_tag(D)), dm, domega, dq,
        limiter, dim_tag(D))
    return ok, (dm, domega, dq)


def test_vector_block_takes_smooth_blocks_and_refuses_the_others():
    smooth = _state(False)
    rough = _state(True)
    ref = F.same_phase_loop(True, VANLEER, F.ACOUSTIC, False, vector=False)
    starts = range(0, smooth["pi"].size - BLOCK, BLOCK)
    mixed = [kb for kb in starts
             if len(set(smooth["phase"][smooth["pi"][kb:kb + BLOCK]])) > 1]
    taken = [kb for kb in starts if kb not in mixed]
    assert mixed and taken
    for kb in taken[:8]:
        ok, rates = _block(smooth, kb)
        assert ok
        for a, b in zip(rates, _rates(ref, smooth, kb, kb + BLOCK)):
            assert np.array_equal(a, b)
    for kb in mixed[:4]:
        ok, rates = _block(smooth, kb)
        assert not ok and all(not np.any(r) for r in rates)
    # the rough state: a single-phase block that the smooth state had taken is refused
    # where it now holds a jump, a floor particle or a mass ratio beyond the limit,
    # and equal to the general path where it is taken (the underflows among them)
    refused = 0
    for kb in taken:
        ok, rates = _block(rough, kb)
        if not ok:
            refused += 1
            assert all(not np.any(r) for r in rates)
        else:
            for a, b in zip(rates, _rates(ref, rough, kb, kb + BLOCK)):
                assert np.array_equal(a, b)
    assert 0 < refused < len(taken)
