"""What a pair does: SPH-ALE Riemann fluxes (PHYSICS.md §2; Vila 1999, Leduc et al. 2009).

For a pair (i, j) with e = e_ij, A = A_ij, w = omega_i omega_j:

  same phase   (rho_E, u_E, p_E) = Riemann(L = i, R = j) sampled at s = v0_ij.e
               dm_i  -= w 2 rho_E (u_E - v0_ij).A                     (dm_j  += the same)
               dq_i  -= w 2 [rho_E u_E (u_E - v0_ij).A + p_E A]         (dq_j  += the same)
               domega_i += w (v0_j - v0_i).A                           (domega_j += the same)
  two phases   acoustic (or exact) star state with each phase's own EOS;
               the Riemann interface moves with the contact, v0_ij.e := u*,
               so no mass crosses it:
               dq_i -= w 2 p* A,  dq_j += w 2 p* A
               domega_i += w 2 (u* e - v0_i).A,  domega_j -= w 2 (u* e - v0_j).A
  wall ghost   the same contact treatment against the mirror state, applied
               to the fluid particle only: p* = p_i + rho_i c_i (u_i - u_w).n
               for the particle's own mirror.

Pair terms of fluid pairs are antisymmetric, so mass and momentum are
conserved to round-off. The loops below are *how* the pairs run (serial
scatter); each is specialised by a factory for one scheme option set
(MUSCL, limiter, Riemann solver), so options that are off cost nothing per pair.
"""
from functools import lru_cache

import numpy as np
from numba import njit

from .eos import RHO0, C0, GAMMA, PREF, eos_density, eos_sound_speed
from .muscl import MINMOD, minmod, van_leer
from .riemann import acoustic_sample, acoustic_star, exact_sample, exact_star

ACOUSTIC, EXACT = 0, 1
RIEMANN_SOLVERS = {"acoustic": ACOUSTIC, "exact": EXACT}


@lru_cache(maxsize=None)
def same_phase_loop(muscl: bool, limiter: int, riemann: int, hydrostatic: bool):
    """Serial loop over same-phase pairs, specialised for one option set.

    ``hydrostatic`` (first order with gravity): the states are carried to the
    pair midpoint along the hydrostatic gradient, p_L = p_i + rho_i g.(x_mid - x_i),
    so that a fluid at rest in equilibrium sees no Riemann wave (well-balanced;
    MUSCL reconstruction does the same through its gradients)."""

    @njit(cache=True)
    def loop(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, grad,
             gvec, dm, domega, dq):
        d = ee.shape[0]
        ul = np.empty(d)
        ur = np.empty(d)
        uE = np.empty(d)
        for kk in range(idx.shape[0]):
            k = idx[kk]
            i = pi[k]
            j = pj[k]
            ph = phasee[i]
            r = rr[k]
            if muscl:
                # reconstruct p and u at the pair midpoint (Van Leer 1979)
                dp = pe[j] - pe[i]
                si = 0.0
                sj = 0.0
                for a in range(d):
                    si += grad[i, 0, a] * ee[a, k]
                    sj += grad[j, 0, a] * ee[a, k]
                if limiter == MINMOD:
                    pl = pe[i] + 0.5 * minmod(si * r, dp)
                    pr = pe[j] - 0.5 * minmod(sj * r, dp)
                else:
                    pl = pe[i] + 0.5 * van_leer(si * r, dp)
                    pr = pe[j] - 0.5 * van_leer(sj * r, dp)
                for b in range(d):
                    du = ue[b, j] - ue[b, i]
                    si = 0.0
                    sj = 0.0
                    for a in range(d):
                        si += grad[i, 1 + b, a] * ee[a, k]
                        sj += grad[j, 1 + b, a] * ee[a, k]
                    if limiter == MINMOD:
                        ul[b] = ue[b, i] + 0.5 * minmod(si * r, du)
                        ur[b] = ue[b, j] - 0.5 * minmod(sj * r, du)
                    else:
                        ul[b] = ue[b, i] + 0.5 * van_leer(si * r, du)
                        ur[b] = ue[b, j] - 0.5 * van_leer(sj * r, du)
                rho0 = eos[ph, RHO0]
                c0 = eos[ph, C0]
                gam = eos[ph, GAMMA]
                pref = eos[ph, PREF]
                rl = eos_density(pl, rho0, c0, gam, pref)
                rrho = eos_density(pr, rho0, c0, gam, pref)
                cl = eos_sound_speed(rl, rho0, c0, gam)
                cr = eos_sound_speed(rrho, rho0, c0, gam)
            else:
                pl = pe[i]
                pr = pe[j]
                rl = rhoe[i]
                rrho = rhoe[j]
                cl = ce[i]
                cr = ce[j]
                if hydrostatic:
                    ge = 0.0
                    for a in range(d):
                        ge += gvec[a] * ee[a, k]
                    pl += 0.5 * r * rhoe[i] * ge
                    pr -= 0.5 * r * rhoe[j] * ge
                for b in range(d):
                    ul[b] = ue[b, i]
                    ur[b] = ue[b, j]
            uln = 0.0
            urn = 0.0
            s = 0.0
            for a in range(d):
                uln += ul[a] * ee[a, k]
                urn += ur[a] * ee[a, k]
                s += 0.5 * (v0e[a, i] + v0e[a, j]) * ee[a, k]
            if riemann == ACOUSTIC:
                rE, unE, pE, side = acoustic_sample(s, rl, uln, pl, cl, rrho, urn, pr, cr)
            else:
                rE, unE, pE, side = exact_sample(
                    s, rl, uln, rrho, urn,
                    eos[ph, RHO0], eos[ph, C0], eos[ph, GAMMA], eos[ph, PREF],
                    eos[ph, RHO0], eos[ph, C0], eos[ph, GAMMA], eos[ph, PREF])
            # u_E: normal part from the Riemann problem, tangential part upwind
            if side < 0.0:
                for a in range(d):
                    uE[a] = ul[a] + (unE - uln) * ee[a, k]
            else:
                for a in range(d):
                    uE[a] = ur[a] + (unE - urn) * ee[a, k]
            rel = 0.0   # (u_E - v0_ij).A
            dv = 0.0    # (v0_j - v0_i).A
            for a in range(d):
                rel += (uE[a] - 0.5 * (v0e[a, i] + v0e[a, j])) * av[a, k]
                dv += (v0e[a, j] - v0e[a, i]) * av[a, k]
            w = omegae[i] * omegae[j]
            fm = 2.0 * w * rE * rel
            dm[i] -= fm
            dm[j] += fm
            for a in range(d):
                fq = 2.0 * w * (rE * uE[a] * rel + pE * av[a, k])
                dq[a, i] -= fq
                dq[a, j] += fq
            domega[i] += w * dv
            domega[j] += w * dv

    return loop


@njit(cache=True)
def _contact_star(riemann, rl, ul, pl, cl, phl, rr_, ur, pr, cr, phr, eos):
    if riemann == ACOUSTIC:
        ps, us, _, _ = acoustic_star(rl, ul, pl, cl, rr_, ur, pr, cr)
    else:
        ps, us, _, _ = exact_star(rl, ul, rr_, ur,
                                  eos[phl, RHO0], eos[phl, C0], eos[phl, GAMMA], eos[phl, PREF],
                                  eos[phr, RHO0], eos[phr, C0], eos[phr, GAMMA], eos[phr, PREF])
    return ps, us


@lru_cache(maxsize=None)
def contact_loop(riemann: int, hydrostatic: bool, wall: bool):
    """Serial loop over contact pairs: two phases (Leduc et al. 2009) or a wall
    ghost. First-order states (carried to the pair midpoint along the
    hydrostatic gradient when ``hydrostatic``), contact-moving interface, no
    mass flux. For a wall pair only the fluid particle i is updated."""

    @njit(cache=True)
    def loop(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, gvec,
             domega, dq):
        d = ee.shape[0]
        for kk in range(idx.shape[0]):
            k = idx[kk]
            i = pi[k]
            j = pj[k]
            uln = 0.0
            urn = 0.0
            for a in range(d):
                uln += ue[a, i] * ee[a, k]
                urn += ue[a, j] * ee[a, k]
            pl = pe[i]
            pr = pe[j]
            if hydrostatic:
                ge = 0.0
                for a in range(d):
                    ge += gvec[a] * ee[a, k]
                pl += 0.5 * rr[k] * rhoe[i] * ge
                pr -= 0.5 * rr[k] * rhoe[j] * ge
            ps, us = _contact_star(riemann, rhoe[i], uln, pl, ce[i], phasee[i],
                                   rhoe[j], urn, pr, ce[j], phasee[j], eos)
            w = omegae[i] * omegae[j]
            vi = 0.0  # (u* e - v0_i).A
            vj = 0.0
            for a in range(d):
                fq = 2.0 * w * ps * av[a, k]
                dq[a, i] -= fq
                if not wall:
                    dq[a, j] += fq
                vi += (us * ee[a, k] - v0e[a, i]) * av[a, k]
                vj += (us * ee[a, k] - v0e[a, j]) * av[a, k]
            domega[i] += 2.0 * w * vi
            if not wall:
                domega[j] -= 2.0 * w * vj

    return loop


# The specialised loops, one per scheme option set, as module globals so that
# the stage (rhs.py) picks one per stage, never per pair. Suffixes: fo/mm/vl
# first order / MUSCL minmod / MUSCL van Leer; ac/ex acoustic / exact
# Riemann solver; g hydrostatic (gravity) states.
_same_fo_ac = same_phase_loop(False, 0, ACOUSTIC, False)
_same_fo_ex = same_phase_loop(False, 0, EXACT, False)
_same_fo_ac_g = same_phase_loop(False, 0, ACOUSTIC, True)
_same_fo_ex_g = same_phase_loop(False, 0, EXACT, True)
_same_mm_ac = same_phase_loop(True, 0, ACOUSTIC, False)
_same_mm_ex = same_phase_loop(True, 0, EXACT, False)
_same_vl_ac = same_phase_loop(True, 1, ACOUSTIC, False)
_same_vl_ex = same_phase_loop(True, 1, EXACT, False)
_iface_ac = contact_loop(ACOUSTIC, False, False)
_iface_ex = contact_loop(EXACT, False, False)
_iface_ac_g = contact_loop(ACOUSTIC, True, False)
_iface_ex_g = contact_loop(EXACT, True, False)
_wall = contact_loop(ACOUSTIC, False, True)
_wall_g = contact_loop(ACOUSTIC, True, True)


def same_phase_variant(muscl: bool, limiter: int, riemann: int, gravity: bool) -> int:
    """Index of the same-phase loop for an option set (see same_phase_fluxes)."""
    if muscl:
        return 4 + 2 * limiter + riemann
    return 2 * int(gravity) + riemann


@njit(cache=True)
def same_phase_fluxes(variant, idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e,
                      phasee, eos, grad, gvec, dm, domega, dq):
    """Run the same-phase loop of one option set (chosen once per stage)."""
    if variant == 0:
        _same_fo_ac(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, grad, gvec, dm, domega, dq)
    elif variant == 1:
        _same_fo_ex(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, grad, gvec, dm, domega, dq)
    elif variant == 2:
        _same_fo_ac_g(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, grad, gvec, dm, domega, dq)
    elif variant == 3:
        _same_fo_ex_g(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, grad, gvec, dm, domega, dq)
    elif variant == 4:
        _same_mm_ac(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, grad, gvec, dm, domega, dq)
    elif variant == 5:
        _same_mm_ex(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, grad, gvec, dm, domega, dq)
    elif variant == 6:
        _same_vl_ac(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, grad, gvec, dm, domega, dq)
    else:
        _same_vl_ex(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, grad, gvec, dm, domega, dq)


@njit(cache=True)
def interface_fluxes(riemann, gravity, idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce,
                     v0e, phasee, eos, gvec, domega, dq):
    """Two-phase pairs: the loop of one option set (chosen once per stage)."""
    if gravity:
        if riemann == ACOUSTIC:
            _iface_ac_g(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, gvec, domega, dq)
        else:
            _iface_ex_g(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, gvec, domega, dq)
    elif riemann == ACOUSTIC:
        _iface_ac(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, gvec, domega, dq)
    else:
        _iface_ex(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, gvec, domega, dq)


@njit(cache=True)
def wall_fluxes(gravity, idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos,
                gvec, domega, dq):
    """Fluid particle against wall ghost: contact flux on the fluid side only
    (no mass flux, no particle crosses the wall)."""
    if gravity:
        _wall_g(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, gvec, domega, dq)
    else:
        _wall(idx, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, gvec, domega, dq)
