"""What a pair does: SPH-ALE Riemann fluxes (docs/METHOD.md §2.2, §3.1, §3.2; Vila 1999, Leduc et al. 2009).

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
               to the fluid particle only: p* = p_i - rho_i c_i (u_i - u_w).n
               for the particle's own mirror (n: the wall's inward normal,
               physics/walls.py; e_ij = -n).
  cavitation   p_E and p* are floored at the phase's cavitation pressure
               (eos.PMIN, -inf without one): a pair never pulls below it.
  low          the acoustic solver of a same-phase pair takes the dissipation
  dissipation  limiter of its phase (eos.DLIM, 0 without one:
               riemann.acoustic_star_lim; Zhang, Hu & Adams 2017), a wall pair
               that of the fluid particle's phase where the particle leaves the
               wall (no upwind term there); an approaching wall pair and
               interface pairs keep the full upwind term.
  mass ratio   a same-phase pair whose masses m = rho omega differ by more than
  limit        the phase's max_mass_ratio (eos.MRAT, inf without one) takes the
               two-phase treatment above (no mass flux), so that the SPH-ALE
               mass fluxes cannot drain a particle far below its neighbours.

Pair terms of fluid pairs are antisymmetric, so mass and momentum are
conserved to round-off. The loops below are *how* the pairs run (serial
scatter over a range [k0, k1) of the stage pair arrays, see neighbours.py);
each is specialised by a factory for one scheme option set (MUSCL, limiter,
Riemann solver, hydrostatic states), so options that are off cost nothing per
pair, and is compiled per dimension (argument ``dtag``, neighbours.dim_tag).
"""
from functools import lru_cache

import numpy as np
from numba import njit

from sphimpact.jit import variant

from sphimpact.physics.eos import (RHO0, C0, GAMMA, PBG, PMIN, PREF, DLIM, MRAT, WAPP, WFO,
                                   density_sound_constants, eos_density_sound,
                                   eos_density_sound_near, near_series, near_series_valid)
from sphimpact.physics.muscl import MINMOD, VANLEER, limited_states
from sphimpact.physics.walls import ghost_slopes
from sphimpact.physics.riemann import (acoustic_contact, acoustic_sample_lim, acoustic_star_lim,
                                       exact_sample, exact_star)

ACOUSTIC, EXACT = 0, 1
RIEMANN_SOLVERS = {"acoustic": ACOUSTIC, "exact": EXACT}
BLOCK = 64  # pairs per block of the same-phase loop (its work arrays stay in L1)


@njit(cache=True, inline="always")
def beyond_mass_ratio(mr, mi, mj):
    """[mass_ratio_limit] The masses m = rho omega of a same-phase pair differ by
    more than the phase's limit mr (inf: none)."""
    return mr < np.inf and (mi * mr < mj or mj * mr < mi)


@njit(cache=True, inline="always")
def vector_rows(dtag):
    """The work rows of _vector_block, one per variable, one column per pair of
    a block: (phi_i, phi_j, grad phi_i . e, grad phi_j . e, phi_L, phi_R, each
    (1 + d, BLOCK) for phi = p, u_0, .., u_{d-1}; rho and c, each (4, BLOCK):
    rows i, j, L, R; (4, BLOCK): v0_ij . e, w = omega_i omega_j, w (v0_j -
    v0_i).A, r; v0_ij (d, BLOCK); the mass flux (BLOCK,) and the momentum
    flux (d, BLOCK)). Inlined into the loop: the compiler then sees fresh
    allocations that alias no other array, and vectorises the block loops
    without run-time overlap checks (called as a function, the MUSCL loop took
    6.4 instead of 4.9 ms at R1, Delta x = 0.1 m)."""
    d = dtag.ndim
    nv = 1 + d
    return (np.empty((nv, BLOCK)), np.empty((nv, BLOCK)), np.empty((nv, BLOCK)),
            np.empty((nv, BLOCK)), np.empty((nv, BLOCK)), np.empty((nv, BLOCK)),
            np.empty((4, BLOCK)), np.empty((4, BLOCK)), np.empty((4, BLOCK)),
            np.empty((d, BLOCK)), np.empty(BLOCK), np.empty((d, BLOCK)))


@njit(cache=True, inline="always", error_model="numpy")
def _vector_block(kb, nb, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, grad,
                  kk, bs, rows, dm, domega, dq, limiter, dtag):
    """The vector path of same_phase_loop (MUSCL, acoustic solver) over the nb pairs
    from kb: True when the block is done (fluxes scattered into dm, domega,
    dq), False, with nothing written but the work rows, when the general path
    must compute it (see there). The loops over q call the general path's own
    limited_states, eos.near_series and acoustic_contact (inlined: no call
    remains) and write out acoustic_sample_lim's sample with selects, the same
    operations in the same order.

    ``rows``: the block's work arrays (vector_rows); ``limiter``: the loop's
    constant. Inlined into the loop by numba's IR inliner, so that the
    constant folds and nothing is called per block (hence the tuple of rows:
    a call of 30 arguments or more is compiled by Python as one *args call,
    which the inliner refuses)."""
    xi, xj, si_, sj_, xl, xr, vrho, vc, vsw, vvm, vfm, vfq = rows
    d = dtag.ndim
    nv = 1 + d
    ph = phasee[pi[kb]]
    mr = eos[ph, MRAT]
    same = True
    # ---- gather (scalar): both particles' values and slopes grad phi . e ----
    for q in range(nb):
        k = kb + q
        i = pi[k]
        j = pj[k]
        if phasee[i] != ph or beyond_mass_ratio(mr, rhoe[i] * omegae[i], rhoe[j] * omegae[j]):
            same = False
        r = rr[k]
        xi[0, q] = pe[i]
        xj[0, q] = pe[j]
        for b in range(d):
            xi[1 + b, q] = ue[b, i]
            xj[1 + b, q] = ue[b, j]
        for v in range(nv):
            gi = 0.0
            gj = 0.0
            for a in range(d):
                gi += grad[i, v, a] * ee[a, k]
                gj += grad[j, v, a] * ee[a, k]
            si_[v, q] = gi
            sj_[v, q] = gj
        vrho[0, q] = rhoe[i]
        vrho[1, q] = rhoe[j]
        vc[0, q] = ce[i]
        vc[1, q] = ce[j]
        s = 0.0
        dv = 0.0
        for a in range(d):
            vma = 0.5 * (v0e[a, i] + v0e[a, j])
            vvm[a, q] = vma
            s += vma * ee[a, k]
            dv += (v0e[a, j] - v0e[a, i]) * av[a, k]
        w = omegae[i] * omegae[j]
        vsw[0, q] = s
        vsw[1, q] = w
        vsw[2, q] = w * dv
        vsw[3, q] = r
    if not same:
        return False
    # ---- the states (vector): MUSCL (limited_states) and the EOS near each side ----
    nbad = 0
    for v in range(nv):
        for q in range(nb):
            xl[v, q], xr[v, q] = limited_states(xi[v, q], xj[v, q], si_[v, q], sj_[v, q],
                                                vsw[3, q], limiter)
    # eos_density_sound_near of both sides: its series (the power counted in nbad)
    pref = eos[ph, PREF]
    pmin = eos[ph, PMIN]
    kp = kk[ph]
    for q in range(nb):
        p_i = xi[0, q]
        p_j = xj[0, q]
        kai = p_i - pref + kp
        kaj = p_j - pref + kp
        inv = 1.0 / (kai * kaj)
        ika = kaj * inv
        ikb = kai * inv
        dl = (xl[0, q] - p_i) * ika
        dr = (xr[0, q] - p_j) * ikb
        good = near_series_valid(dl, ika, p_i, pmin) and near_series_valid(dr, ikb, p_j, pmin)
        nbad += 0 if good else 1
        vrho[2, q], vc[2, q] = near_series(dl, vrho[0, q], vc[0, q], bs, ph)
        vrho[3, q], vc[3, q] = near_series(dr, vrho[1, q], vc[1, q], bs, ph)
    if nbad > 0:
        return False
    # ---- Riemann problems (acoustic_sample_lim) and fluxes (vector) ----
    eta = eos[ph, DLIM]
    pc = eos[ph, PMIN]
    pbg = eos[ph, PBG]
    for q in range(nb):
        k = kb + q
        uln = 0.0
        urn = 0.0
        for a in range(d):
            uln += xl[1 + a, q] * ee[a, k]
            urn += xr[1 + a, q] * ee[a, k]
        pl = xl[0, q]
        pr = xr[0, q]
        rl = vrho[2, q]
        rrho = vrho[3, q]
        cl = vc[2, q]
        cr = vc[3, q]
        s = vsw[0, q]
        pstar, ustar = acoustic_contact(rl, uln, pl, cl, rrho, urn, pr, cr, eta)
        # the sample on the ray s: left/right state, or the star state of the side
        left = s <= ustar
        rE = rl + (pstar - pl) / (cl * cl) if left else rrho + (pstar - pr) / (cr * cr)
        unE = ustar
        pE = pstar
        if s <= uln - cl:
            rE = rl
            unE = uln
            pE = pl
        elif s >= urn + cr:
            rE = rrho
            unE = urn
            pE = pr
        if pE < pc:
            pE = pc
        w = vsw[1, q]
        pq = pE - pbg
        rel = 0.0
        for a in range(d):
            # u_E: normal part from the Riemann problem, tangential part upwind
            uEa = xl[1 + a, q] + (unE - uln) * ee[a, k] if left else (
                xr[1 + a, q] + (unE - urn) * ee[a, k])
            rel += (uEa - vvm[a, q]) * av[a, k]
            vfq[a, q] = uEa
        vfm[q] = 2.0 * w * rE * rel
        for a in range(d):
            vfq[a, q] = 2.0 * w * (rE * vfq[a, q] * rel + pq * av[a, k])
    # ---- scatter (scalar) ----
    for q in range(nb):
        k = kb + q
        i = pi[k]
        j = pj[k]
        fm = vfm[q]
        dm[i] -= fm
        dm[j] += fm
        for a in range(d):
            dq[a, i] -= vfq[a, q]
            dq[a, j] += vfq[a, q]
        domega[i] += vsw[2, q]
        domega[j] += vsw[2, q]
    return True


@lru_cache(maxsize=None)
def same_phase_loop(muscl: bool, limiter: int, riemann: int, hydrostatic: bool,
                    vector: bool = True):
    """Serial loop over the same-phase pairs [k0, k1), specialised for one
    option set.

    The pairs go by blocks of BLOCK. With MUSCL and the acoustic solver (and
    ``vector``) a block goes first through the *vector path* (docs/METHOD.md §7.4): a
    scalar gather of both particles' values and slopes into the block's rows
    (one per variable, one column per pair), then the MUSCL states, the EOS of
    the states, the Riemann problems and the fluxes as loops over the block's
    pairs with selects and no call, which the compiler turns into SIMD
    instructions (8 pairs per instruction with AVX-512), then the scalar
    scatter. Its operations, and their order, are those of the general path
    below, so the result is the same bit for bit (tests/physics/
    test_flux_vector_path.py). A block whose pairs belong to two phases, that
    holds a pair beyond its phase's mass-ratio limit, or that needs the EOS
    power of eos_density_sound_near (a state beyond the series' range, a
    particle on the cavitation floor) is computed by the general path instead. (First
    order, the vector path measured no faster than the general one: its
    states are the particles' own, the gather and the scatter are the loop.)

    The general path, in two passes: the left/right states of every pair of
    the block (reconstruction and EOS), then the Riemann problems and the
    scatter. Each pass is a short loop body whose pairs are independent, so
    the processor overlaps consecutive pairs (the states of a pair are a long
    chain: limiter division, power, square root).

    ``hydrostatic`` (first order with gravity): the states are carried to the
    pair midpoint along the hydrostatic gradient, p_L = p_i + rho_i g.(x_mid - x_i),
    so that a fluid at rest in equilibrium sees no Riemann wave (well-balanced;
    MUSCL reconstruction does the same through its gradients).

    ``vector = False`` compiles the general path alone (the tests' reference)."""
    fast = vector and muscl and riemann == ACOUSTIC

    def loop(k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos, grad,
             gvec, dm, domega, dq, dtag):
        d = dtag.ndim   # dtag: an array of ndim d, so that d is a compile-time constant
        nv = 1 + d      # the reconstructed variables p, u_0, .., u_{d-1}
        # block work arrays: p, rho, c and u of both sides
        bpl = np.empty(BLOCK)
        bpr = np.empty(BLOCK)
        brl = np.empty(BLOCK)
        brr = np.empty(BLOCK)
        bcl = np.empty(BLOCK)
        bcr = np.empty(BLOCK)
        bul = np.empty((BLOCK, d))
        bur = np.empty((BLOCK, d))
        uE = np.empty(d)
        vm = np.empty(d)
        rows = vector_rows(dtag)      # [vector path] the block's rows
        kk, ig, bs = density_sound_constants(eos)   # per-phase EOS constants
        for kb in range(k0, k1, BLOCK):
            ke = min(kb + BLOCK, k1)
            if fast:
                # [vector path] the block at once, where it can (see above)
                if _vector_block(kb, ke - kb, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce,
                                 v0e, phasee, eos, grad, kk, bs, rows, dm, domega, dq,
                                 limiter, dtag):
                    continue
            # ---- pass 1: the states of the block's pairs ----
            for k in range(kb, ke):
                q = k - kb
                i = pi[k]
                j = pj[k]
                r = rr[k]
                if muscl:
                    # reconstruct p and u at the pair midpoint (Van Leer 1979)
                    ph = phasee[i]
                    si = 0.0
                    sj = 0.0
                    for a in range(d):
                        si += grad[i, 0, a] * ee[a, k]
                        sj += grad[j, 0, a] * ee[a, k]
                    pl, pr = limited_states(pe[i], pe[j], si, sj, r, limiter)
                    for b in range(d):
                        si = 0.0
                        sj = 0.0
                        for a in range(d):
                            si += grad[i, 1 + b, a] * ee[a, k]
                            sj += grad[j, 1 + b, a] * ee[a, k]
                        bul[q, b], bur[q, b] = limited_states(ue[b, i], ue[b, j], si, sj, r,
                                                              limiter)
                    rho0 = eos[ph, RHO0]
                    c0 = eos[ph, C0]
                    pref = eos[ph, PREF]
                    pmin = eos[ph, PMIN]
                    # rho(p) and c near each particle's own state (no power: eos.py),
                    # 1 / (K a) of both sides from one division
                    kai = pe[i] - pref + kk[ph]
                    kaj = pe[j] - pref + kk[ph]
                    inv = 1.0 / (kai * kaj)
                    rl, cl = eos_density_sound_near(pl, pe[i], rhoe[i], ce[i], kaj * inv, pmin,
                                                    rho0, c0, kk[ph], ig[ph], pref, bs, ph)
                    rrho, cr = eos_density_sound_near(pr, pe[j], rhoe[j], ce[j], kai * inv,
                                                      pmin, rho0, c0, kk[ph], ig[ph], pref, bs,
                                                      ph)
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
                        bul[q, b] = ue[b, i]
                        bur[q, b] = ue[b, j]
                bpl[q] = pl
                bpr[q] = pr
                brl[q] = rl
                brr[q] = rrho
                bcl[q] = cl
                bcr[q] = cr
            # ---- pass 2: Riemann problems, fluxes, scatter ----
            for k in range(kb, ke):
                q = k - kb
                i = pi[k]
                j = pj[k]
                pl = bpl[q]
                pr = bpr[q]
                uln = 0.0
                urn = 0.0
                s = 0.0
                for a in range(d):
                    vm[a] = 0.5 * (v0e[a, i] + v0e[a, j])
                    uln += bul[q, a] * ee[a, k]
                    urn += bur[q, a] * ee[a, k]
                    s += vm[a] * ee[a, k]
                ph = phasee[i]
                mr = eos[ph, MRAT]
                if beyond_mass_ratio(mr, rhoe[i] * omegae[i], rhoe[j] * omegae[j]):
                    # [mass_ratio_limit] masses more unequal than the phase's limit (inf:
                    # none) exchange none: the interface moves with the contact, as a
                    # two-phase pair's (contact_loop; METHOD §2.8)
                    if riemann == ACOUSTIC:
                        ps, us = acoustic_contact(brl[q], uln, pl, bcl[q], brr[q], urn, pr,
                                                  bcr[q], eos[ph, DLIM])
                    else:
                        ps, us, _, _ = exact_star(
                            brl[q], uln, brr[q], urn,
                            eos[ph, RHO0], eos[ph, C0], eos[ph, GAMMA], eos[ph, PREF],
                            eos[ph, RHO0], eos[ph, C0], eos[ph, GAMMA], eos[ph, PREF])
                    if ps < eos[ph, PMIN]:
                        ps = eos[ph, PMIN]
                    w = omegae[i] * omegae[j]
                    pq = ps - eos[ph, PBG]
                    vi = 0.0    # (u* e - v0_i).A
                    vj = 0.0
                    for a in range(d):
                        fq = 2.0 * w * pq * av[a, k]
                        dq[a, i] -= fq
                        dq[a, j] += fq
                        vi += (us * ee[a, k] - v0e[a, i]) * av[a, k]
                        vj += (us * ee[a, k] - v0e[a, j]) * av[a, k]
                    domega[i] += 2.0 * w * vi
                    domega[j] -= 2.0 * w * vj
                    continue
                if riemann == ACOUSTIC:
                    # [low_dissipation] the phase's limiter (0: none; METHOD §2.3)
                    rE, unE, pE, side = acoustic_sample_lim(s, brl[q], uln, pl, bcl[q], brr[q],
                                                            urn, pr, bcr[q], eos[ph, DLIM])
                else:
                    rE, unE, pE, side = exact_sample(
                        s, brl[q], uln, brr[q], urn,
                        eos[ph, RHO0], eos[ph, C0], eos[ph, GAMMA], eos[ph, PREF],
                        eos[ph, RHO0], eos[ph, C0], eos[ph, GAMMA], eos[ph, PREF])
                # [cavitation] no tension below the phase's p_cav (-inf: none; METHOD §3.6)
                pc = eos[ph, PMIN]
                if pE < pc:
                    pE = pc
                # u_E: normal part from the Riemann problem, tangential part upwind
                if side < 0.0:
                    for a in range(d):
                        uE[a] = bul[q, a] + (unE - uln) * ee[a, k]
                else:
                    for a in range(d):
                        uE[a] = bur[q, a] + (unE - urn) * ee[a, k]
                rel = 0.0   # (u_E - v0_ij).A
                dv = 0.0    # (v0_j - v0_i).A
                for a in range(d):
                    rel += (uE[a] - vm[a]) * av[a, k]
                    dv += (v0e[a, j] - v0e[a, i]) * av[a, k]
                w = omegae[i] * omegae[j]
                fm = 2.0 * w * rE * rel
                dm[i] -= fm
                dm[j] += fm
                # [refinement] the momentum flux of p - p_b (0 without refinement zones)
                pq = pE - eos[phasee[i], PBG]
                for a in range(d):
                    fq = 2.0 * w * (rE * uE[a] * rel + pq * av[a, k])
                    dq[a, i] -= fq
                    dq[a, j] += fq
                domega[i] += w * dv
                domega[j] += w * dv

    return variant(loop, "same_" + same_phase_tag(muscl, limiter, riemann, hydrostatic)
                   + ("" if vector else "_ref"), error_model="numpy")


@lru_cache(maxsize=None)
def contact_loop(riemann: int, hydrostatic: bool, wall: bool, force: bool = False,
                 per_ghost: bool = False, limiter: int = -1):
    """Serial loop over contact pairs: two phases (Leduc et al. 2009) or a wall
    ghost. First-order states (carried to the pair midpoint along the
    hydrostatic gradient when ``hydrostatic``), contact-moving interface, no
    mass flux. For a wall pair only the fluid particle i is updated; with
    ``force``, the reaction of the pairs whose ghost mirrors in wall ``frow``
    (gwalls: the ghosts' mirror walls) and whose particle is owned (i < nown:
    under MPI each pair is summed on one rank) is summed into fsum (d,): the
    fluid's force on that wall (physics/spring_wall.py). With ``per_ghost``
    instead, the reaction of every owned pair is summed per ghost into fsum
    (d, n_ghost) (the loads of an elastic wall panel, physics/wall_panel.py;
    gwalls and frow not read). Without either, frow, nown and fsum are not
    read.

    ``limiter`` >= 0 (a wall loop, [wall_muscl]; MINMOD or VANLEER): a pair
    whose ghost mirrors a particle of i's phase takes MUSCL states at the pair
    midpoint, as a same-phase pair does, the ghost's gradient being the
    mirror of its source's (walls.ghost_slopes): the mirrored flow seen as one
    flow across the plane, so that a wall or symmetry plane is no more
    dissipative than the interior (docs/METHOD.md §3.2). The fluid gradients
    ``grad``, the ghosts' sources ``gsrc`` and the wall table ``wtab`` are
    read only then; other-phase ghosts keep first-order states, and so do
    the wall pairs of a phase whose WFO column is set (phases.<name>.wall_muscl
    = false: e.g. a gas whose particles recede from a wall). Where the
    phase table's WAPP column is set (numerics.wall_approach_upwind) the pair
    of a particle with its own mirror keeps the first-order state while the
    particle approaches it (the wall's impermeability)."""

    def loop(k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee,
             omegar, rhor, ur, pr_, cr, v0r, phaser, eos, gvec, domega, dq, gwalls, frow, nown,
             fsum, grad, gsrc, wtab, dtag):
        d = dtag.ndim   # dtag: an array of ndim d, so that d is a compile-time constant
        sl = np.empty(1 + d)    # [wall_muscl] slopes grad phi . e of the fluid side,
        sg = np.empty(1 + d)    # of the ghost side (phi = p, u_0, .., u_{d-1})
        wk = np.empty((2, d))   # work vectors of ghost_slopes
        kk, ig, _ = density_sound_constants(eos)   # [wall_muscl] per-phase EOS constants
        for k in range(k0, k1):
            i = pi[k]
            j = pj[k]
            uln = 0.0
            urn = 0.0
            rl = rhoe[i]
            rrho = rhor[j]
            cl = ce[i]
            crr = cr[j]
            pl = pe[i]
            pr = pr_[j]
            # [wall_muscl] same-phase ghosts, unless the phase keeps first-order wall pairs
            recon = limiter >= 0 and phaser[j] == phasee[i] and eos[phasee[i], WFO] == 0.0
            if recon and eos[phasee[i], WAPP] > 0.0 and gsrc[j] == i:
                # [wall_approach_upwind] the particle's own mirror, approached: the
                # first-order state, p* = p + rho c u_n (the wall's impermeability)
                for a in range(d):
                    uln += ue[a, i] * ee[a, k]
                    urn += ur[a, j] * ee[a, k]
                recon = uln <= urn
                uln = 0.0
                urn = 0.0
            if recon:
                # [wall_muscl] MUSCL states of p and u at the pair midpoint (muscl.py)
                r = rr[k]
                ph = phasee[i]
                ghost_slopes(k, i, gsrc[j], j, ee, grad, rhoe, gvec, gwalls, wtab, sl, sg, wk)
                pl, pr = limited_states(pe[i], pr_[j], sl[0], sg[0], r, limiter)
                for a in range(d):
                    ua, ub = limited_states(ue[a, i], ur[a, j], sl[1 + a], sg[1 + a], r, limiter)
                    uln += ua * ee[a, k]
                    urn += ub * ee[a, k]
                rho0 = eos[ph, RHO0]
                c0 = eos[ph, C0]
                rl, cl = eos_density_sound(pl, rho0, c0, kk[ph], ig[ph], eos[ph, PREF])
                rrho, crr = eos_density_sound(pr, rho0, c0, kk[ph], ig[ph], eos[ph, PREF])
            else:
                for a in range(d):
                    uln += ue[a, i] * ee[a, k]
                    urn += ur[a, j] * ee[a, k]
            if hydrostatic and not recon:
                ge = 0.0
                for a in range(d):
                    ge += gvec[a] * ee[a, k]
                pl += 0.5 * rr[k] * rhoe[i] * ge
                pr -= 0.5 * rr[k] * rhor[j] * ge
            if riemann == ACOUSTIC:
                # [low_dissipation] a wall pair takes the fluid phase's limiter where the
                # particle leaves the wall, the full term where it approaches (the wall's
                # impermeability; METHOD §2.3)
                eta = eos[phasee[i], DLIM] if wall and uln < urn else 0.0
                ps, us, _, _ = acoustic_star_lim(rl, uln, pl, cl, rrho, urn, pr, crr, eta)
            else:
                phl = phasee[i]
                phr = phaser[j]
                ps, us, _, _ = exact_star(
                    rhoe[i], uln, rhor[j], urn,
                    eos[phl, RHO0], eos[phl, C0], eos[phl, GAMMA], eos[phl, PREF],
                    eos[phr, RHO0], eos[phr, C0], eos[phr, GAMMA], eos[phr, PREF])
            # [cavitation] the contact cannot pull below either side's p_cav
            pc = max(eos[phasee[i], PMIN], eos[phaser[j], PMIN])
            if ps < pc:
                ps = pc
            w = omegae[i] * omegar[j]
            vi = 0.0  # (u* e - v0_i).A
            vj = 0.0
            on = False
            if per_ghost and i < nown:
                on = True
            elif force and i < nown:   # the ghost mirrors in the spring-mounted wall
                for sm in range(gwalls.shape[1]):
                    if gwalls[j, sm] == frow:
                        on = True
            pq = ps - eos[phasee[i], PBG]   # [refinement] p - p_b (METHOD §2.8)
            for a in range(d):
                fq = 2.0 * w * pq * av[a, k]
                dq[a, i] -= fq
                if not wall:
                    dq[a, j] += fq
                if per_ghost and on:
                    fsum[a, j] += fq
                elif force and on:
                    fsum[a] += fq
                vi += (us * ee[a, k] - v0e[a, i]) * av[a, k]
                if not wall:
                    vj += (us * ee[a, k] - v0r[a, j]) * av[a, k]
            domega[i] += 2.0 * w * vi
            if not wall:
                domega[j] -= 2.0 * w * vj

    tag = ("wall_" if wall else "iface_") + ("ac" if riemann == ACOUSTIC else "ex") + (
        "_g" if hydrostatic else "") + ("_f" if force else "") + ("_fg" if per_ghost else "") + (
        "" if limiter < 0 else ("_mm" if limiter == MINMOD else "_vl"))
    return variant(loop, tag)


def same_phase_tag(muscl: bool, limiter: int, riemann: int, hydrostatic: bool) -> str:
    """fo/mm/vl (first order, MUSCL minmod, MUSCL van Leer), ac/ex (Riemann
    solver), g (hydrostatic states): the suffix of a same-phase loop's name."""
    rec = ("mm" if limiter == MINMOD else "vl") if muscl else "fo"
    return f"{rec}_{'ac' if riemann == ACOUSTIC else 'ex'}" + ("_g" if hydrostatic else "")


# The specialised loops, one per scheme option set, as module globals so that
# the stage (engine/stepper.py) picks one per effect set (at compile time, never per
# pair). Suffixes: fo/mm/vl first order / MUSCL minmod / MUSCL van Leer;
# ac/ex acoustic / exact Riemann solver; g hydrostatic (gravity) states.
# Arguments: (k0, k1, pair arrays pi, pj, r, e, A, fluid state omega, rho, u,
# p, c, v0, phase, [contact loops: the state of j: fluid or ghost], eos, ...);
# f: a wall loop that also sums the force on the spring-mounted wall; fg: per ghost
# (the loads of an elastic wall panel).
same_fo_ac = same_phase_loop(False, 0, ACOUSTIC, False)
same_fo_ex = same_phase_loop(False, 0, EXACT, False)
same_fo_ac_g = same_phase_loop(False, 0, ACOUSTIC, True)
same_fo_ex_g = same_phase_loop(False, 0, EXACT, True)
same_mm_ac = same_phase_loop(True, 0, ACOUSTIC, False)
same_mm_ex = same_phase_loop(True, 0, EXACT, False)
same_vl_ac = same_phase_loop(True, 1, ACOUSTIC, False)
same_vl_ex = same_phase_loop(True, 1, EXACT, False)
iface_ac = contact_loop(ACOUSTIC, False, False)
iface_ex = contact_loop(EXACT, False, False)
iface_ac_g = contact_loop(ACOUSTIC, True, False)
iface_ex_g = contact_loop(EXACT, True, False)
wall_ac = contact_loop(ACOUSTIC, False, True)
wall_ac_g = contact_loop(ACOUSTIC, True, True)
wall_ac_f = contact_loop(ACOUSTIC, False, True, True)      # f: the force on a spring wall
wall_ac_g_f = contact_loop(ACOUSTIC, True, True, True)
wall_ac_fg = contact_loop(ACOUSTIC, False, True, False, True)   # fg: per-ghost forces (panel)
wall_ac_g_fg = contact_loop(ACOUSTIC, True, True, False, True)
wall_ac_mm = contact_loop(ACOUSTIC, False, True, False, False, MINMOD)   # [wall_muscl]
wall_ac_vl = contact_loop(ACOUSTIC, False, True, False, False, VANLEER)
wall_ac_g_mm = contact_loop(ACOUSTIC, True, True, False, False, MINMOD)
wall_ac_g_vl = contact_loop(ACOUSTIC, True, True, False, False, VANLEER)
wall_ac_fg_mm = contact_loop(ACOUSTIC, False, True, False, True, MINMOD)   # [wall_muscl] panel
wall_ac_fg_vl = contact_loop(ACOUSTIC, False, True, False, True, VANLEER)
wall_ac_g_fg_mm = contact_loop(ACOUSTIC, True, True, False, True, MINMOD)
wall_ac_g_fg_vl = contact_loop(ACOUSTIC, True, True, False, True, VANLEER)


@njit(cache=True)
def same_phase(variant, k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos,
               grad, gvec, dm, domega, dq, dtag):
    """The same-phase loop of a variant (same_phase_variant): one branch per
    call, none per pair. Every variant is compiled into it once per dimension
    (and cached), so that the stage and engine/threads.py call a single function."""
    if variant == 0:
        same_fo_ac(k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos,
                   grad, gvec, dm, domega, dq, dtag)
    elif variant == 1:
        same_fo_ex(k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos,
                   grad, gvec, dm, domega, dq, dtag)
    elif variant == 2:
        same_fo_ac_g(k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos,
                     grad, gvec, dm, domega, dq, dtag)
    elif variant == 3:
        same_fo_ex_g(k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos,
                     grad, gvec, dm, domega, dq, dtag)
    elif variant == 4:
        same_mm_ac(k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos,
                   grad, gvec, dm, domega, dq, dtag)
    elif variant == 5:
        same_mm_ex(k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos,
                   grad, gvec, dm, domega, dq, dtag)
    elif variant == 6:
        same_vl_ac(k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos,
                   grad, gvec, dm, domega, dq, dtag)
    else:
        same_vl_ex(k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, eos,
                   grad, gvec, dm, domega, dq, dtag)


@njit(cache=True)
def wall_muscl(variant, k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee,
               omegar, rhor, ur, pr_, cr, v0r, phaser, eos, gvec, domega, dq, gwalls, frow, nown,
               fsum, grad, gsrc, wtab, dtag):
    """[wall_muscl] The rigid-wall loop with MUSCL states of a variant
    (wall_muscl_variant): one branch per call, none per pair."""
    if variant == 0:
        wall_ac_mm(
            k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, omegar,
            rhor, ur, pr_, cr, v0r, phaser, eos, gvec, domega, dq, gwalls, frow, nown,
            fsum, grad, gsrc, wtab, dtag)
    elif variant == 1:
        wall_ac_vl(
            k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, omegar,
            rhor, ur, pr_, cr, v0r, phaser, eos, gvec, domega, dq, gwalls, frow, nown,
            fsum, grad, gsrc, wtab, dtag)
    elif variant == 2:
        wall_ac_g_mm(
            k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, omegar,
            rhor, ur, pr_, cr, v0r, phaser, eos, gvec, domega, dq, gwalls, frow, nown,
            fsum, grad, gsrc, wtab, dtag)
    else:
        wall_ac_g_vl(
            k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, omegar,
            rhor, ur, pr_, cr, v0r, phaser, eos, gvec, domega, dq, gwalls, frow, nown,
            fsum, grad, gsrc, wtab, dtag)


@njit(cache=True)
def panel_muscl(variant, k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee,
                omegar, rhor, ur, pr_, cr, v0r, phaser, eos, gvec, domega, dq, gwalls, frow, nown,
                fsum, grad, gsrc, wtab, dtag):
    """[wall_muscl] The elastic wall panel's loop with MUSCL states, a variant
    as in wall_muscl: it also sums the reaction per ghost into fsum (d, n_ghost),
    the panel's loads (physics/wall_panel.py). A dispatcher of its own, so that
    a scene without a panel does not compile its four loops."""
    if variant == 0:
        wall_ac_fg_mm(
            k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, omegar,
            rhor, ur, pr_, cr, v0r, phaser, eos, gvec, domega, dq, gwalls, frow, nown,
            fsum, grad, gsrc, wtab, dtag)
    elif variant == 1:
        wall_ac_fg_vl(
            k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, omegar,
            rhor, ur, pr_, cr, v0r, phaser, eos, gvec, domega, dq, gwalls, frow, nown,
            fsum, grad, gsrc, wtab, dtag)
    elif variant == 2:
        wall_ac_g_fg_mm(
            k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, omegar,
            rhor, ur, pr_, cr, v0r, phaser, eos, gvec, domega, dq, gwalls, frow, nown,
            fsum, grad, gsrc, wtab, dtag)
    else:
        wall_ac_g_fg_vl(
            k0, k1, pi, pj, rr, ee, av, omegae, rhoe, ue, pe, ce, v0e, phasee, omegar,
            rhor, ur, pr_, cr, v0r, phaser, eos, gvec, domega, dq, gwalls, frow, nown,
            fsum, grad, gsrc, wtab, dtag)


def wall_muscl_variant(gravity: bool, vanleer: bool) -> int:
    """Index of the MUSCL wall loop in wall_muscl and panel_muscl:
    2 * gravity + (van Leer, else minmod)."""
    return 2 * int(gravity) + int(vanleer)


def same_phase_variant(muscl: bool, limiter: int, riemann: int, gravity: bool) -> int:
    """Index of the same-phase loop for an option set: 0-3 first order
    (2 * gravity + riemann), 4-7 MUSCL (4 + 2 * limiter + riemann)."""
    if muscl:
        return 4 + 2 * limiter + riemann
    return 2 * int(gravity) + riemann
