"""Particle shifting and the kernel-sum filling ratio (docs/METHOD.md §3.3).

Filling ratio (the void-cavity criterion): the kernel sum

    C_i = omega_i W(0, h_i) + sum_j omega_j W_ij        (every neighbour, ghosts included)

is ~1 inside a filled region and drops towards ~0.5 at a free surface and
lower in an empty cavity. ``kernel_sums`` returns min_i C_i, recorded every
step (variable ``filling_min``), and the count of void-flagged particles
(``void_particles``, see ``kernel_sums``).

Shifting (Oger et al. 2016, JCP 313, in the SPH-ALE form: the shift is put
into the transport velocity, v0_i = u_i + du_i, and all the ALE terms are kept
- mass and volume fluxes through the moving Riemann interfaces account for
it, so mass per phase is still conserved to round-off):

    du_i = -C_s h_i U_k sum_j omega_j [1 + R (W_ij / W(dx_i, h_ij))^4] grad_i W_ij

(a Fickian concentration-gradient shift with the tensile-correction factor of
Sun et al. 2017, R = 0.2), U_k = the largest speed in the particle's phase k,
|du_i| capped at U_k / 2 (with numerics.shifting_local_speed, U_k is replaced
by the local U_i = max |u_j| over the particle's same-phase support, as
Skillen et al. 2013 scale the shift by the particle's own speed). The sum
runs over same-phase neighbours and every wall ghost (so a wall does not look
like a free surface). No shifting across the phase interface (Mokos et al.
2017): a particle with any neighbour of the other phase (fluid or ghost)
keeps du = 0, so the interface is moved by the flow alone and no mass crosses
it.
"""
import numpy as np
from numba import njit

from sphimpact.physics.kernels import kernel_shape, kernel_w, kernel_w_ih, lattice_spacing

DEFAULT_COEFFICIENT = 2.0   # C_s, for scenes without numerics.shifting_coefficient
TENSILE_R = 0.2   # Sun et al. (2017)
MAX_FRACTION = 0.5  # |du| <= MAX_FRACTION * U_phase
#: A particle away from walls and the interface is void-flagged where its
#: position divergence is below VOID_DIVERGENCE * d (0.75 d, as SPHinXsys'
#: free-surface indicator).
VOID_DIVERGENCE = 0.75


@njit(cache=True)
def kernel_sums(k_s, k_w, k_m, pi, pj, rr, ff, h, omega, gh, gomega, out, divr, near, n_min,
                dtag):
    """out_i = C_i (filling ratio, see above) and divr_i = div r_i (position
    divergence); returns (min C_i, the number of void-flagged particles, min C_i
    over the particles away from walls and the interface) over the particles
    [0, n_min) (the owned ones under MPI; inf when there are none).

    Void flag (docs/METHOD.md §3.4; SPHinXsys' surface indicator): the
    position divergence div r_i = sum_j omega_j r_ij F_ij (the trace of the
    moment matrix, = d where the neighbourhood is complete) below
    VOID_DIVERGENCE d, for a particle with no wall ghost and no particle of
    another phase among its neighbours (near walls and at the interface an
    incomplete sum is expected, away from them it is a hole).
    The wall ghosts enter C_i and div r_i (at a wall the mirror completes the
    support: div r ~ d there, and only a free surface or a hole leaves it low,
    the test of the surface-respecting shift, shifting_finish).
    Pairs: fluid [0, k_s) and [k_w, k_m), ghost [k_s, k_w) (pj = ghost)."""
    kernel_sums_start(h, omega, out, divr, near, dtag)
    kernel_sums_pairs(0, k_s, pi, pj, rr, ff, h, omega, out, divr, dtag)
    return kernel_sums_finish(k_s, k_w, k_m, pi, pj, rr, ff, h, omega, gh, gomega, out, divr,
                              near, n_min, dtag)


@njit(cache=True, inline="always")
def kernel_sums_start(h, omega, out, divr, near, dtag):
    """kernel_sums' self terms: out_i = omega_i W(0, h_i), divr_i = 0, near_i = 0."""
    d = dtag.ndim
    for i in range(out.shape[0]):
        out[i] = omega[i] * kernel_w(0.0, h[i], d)
        divr[i] = 0.0
        near[i] = 0


@njit(cache=True)
def kernel_sums_pairs(k0, k1, pi, pj, rr, ff, h, omega, out, divr, dtag):
    """kernel_sums' fluid pairs [k0, k1) into out and divr (both particles): the
    same-phase pairs (on threads for many pairs, engine/threads.py), then the
    two-phase ones."""
    d = dtag.ndim
    for k in range(k0, k1):
        i = pi[k]
        j = pj[k]
        w = kernel_w_ih(rr[k], 1.0 / (0.5 * (h[i] + h[j])), d)
        out[i] += omega[j] * w
        out[j] += omega[i] * w
        t = rr[k] * ff[k]
        divr[i] += omega[j] * t
        divr[j] += omega[i] * t


@njit(cache=True)
def kernel_sums_finish(k_s, k_w, k_m, pi, pj, rr, ff, h, omega, gh, gomega, out, divr, near,
                       n_min, dtag):
    """kernel_sums' two-phase pairs [k_w, k_m) (which flag the interface), its
    ghost pairs [k_s, k_w), then the minima and the void count."""
    d = dtag.ndim
    kernel_sums_pairs(k_w, k_m, pi, pj, rr, ff, h, omega, out, divr, dtag)
    for k in range(k_w, k_m):           # two phases: the interface
        near[pi[k]] = 1
        near[pj[k]] = 1
    for k in range(k_s, k_w):
        i = pi[k]
        g = pj[k]
        out[i] += gomega[g] * kernel_w_ih(rr[k], 1.0 / (0.5 * (h[i] + gh[g])), d)
        divr[i] += gomega[g] * rr[k] * ff[k]   # a wall completes div r (the surface test)
        near[i] = 1
    cmin = np.inf
    cbulk = np.inf
    nvoid = 0
    for i in range(n_min):
        if out[i] < cmin:
            cmin = out[i]
        if near[i] == 0:
            if out[i] < cbulk:
                cbulk = out[i]
            if divr[i] < VOID_DIVERGENCE * d:
                nvoid += 1
    return cmin, nvoid, cbulk


@njit(cache=True, inline="always")
def _speed2(u, i, d):
    """|u_i|^2."""
    s = 0.0
    for a in range(d):
        s += u[a, i] * u[a, i]
    return s


@njit(cache=True)
def phase_speed_max(u, phase, umax):
    """umax[k] = max |u_i| over the particles of phase k (U_k above)."""
    d = u.shape[0]
    umax[:] = 0.0
    for i in range(u.shape[1]):
        s2 = _speed2(u, i, d)
        if s2 > umax[phase[i]]:
            umax[phase[i]] = s2
    for q in range(umax.shape[0]):
        umax[q] = np.sqrt(umax[q])


@njit(cache=True, inline="always")
def tensile_factor(w, wdx):
    """1 + R (W_ij / W(dx_i, h_ij))^4 from the two kernel shapes (1 where W(dx_i) = 0)."""
    if wdx > 0.0:
        z = w / wdx
        z2 = z * z
        return 1.0 + TENSILE_R * (z2 * z2)
    return 1.0


#: pairs per block of shifting_gradient_same (its work rows stay in L1)
SHIFT_BLOCK = 64


@njit(cache=True, error_model="numpy")
def shifting_gradient_same(k0, k1, pi, pj, rr, ee, ff, h, omega, grad, dtag):
    """grad_i += sum_j omega_j f_ij grad_i W_ij over the same-phase pairs
    [k0, k1) (antisymmetric kernel gradient with the tensile factor f). The
    shift is this sum (on threads for many pairs, engine/threads.py), then
    ``shifting_finish``; the stage (engine/stepper.py) zeroes grad first.

    By blocks of SHIFT_BLOCK pairs: gather h and omega of both particles,
    the pairs' factors omega_j f_ij and omega_i f_ji in a loop without a
    branch or a call that remains after inlining (the compiler's SIMD
    instructions: the division, the roots and the tensile divisions of 8
    pairs at once with AVX-512; in 3D the cube root is a power, a call, and
    the loop stays scalar), then the scatter; the same operations in the same
    order as pair by pair (docs/METHOD.md §7.4)."""
    d = dtag.ndim
    hw = np.empty((2, SHIFT_BLOCK))    # h_i, h_j
    ow = np.empty((2, SHIFT_BLOCK))    # omega_i, omega_j
    cf = np.empty((2, SHIFT_BLOCK))    # omega_j f_ij, omega_i f_ji
    for kb in range(k0, k1, SHIFT_BLOCK):
        nb = min(SHIFT_BLOCK, k1 - kb)
        for q in range(nb):
            i = pi[kb + q]
            j = pj[kb + q]
            hw[0, q] = h[i]
            hw[1, q] = h[j]
            ow[0, q] = omega[i]
            ow[1, q] = omega[j]
        for q in range(nb):
            ihij = 1.0 / (0.5 * (hw[0, q] + hw[1, q]))
            # W_ij / W(dx_i, h_ij): the kernel's norm cancels, a ratio of shapes
            w = kernel_shape(rr[kb + q] * ihij, d)
            fi = tensile_factor(w, kernel_shape(lattice_spacing(ow[0, q], d) * ihij, d))
            fj = tensile_factor(w, kernel_shape(lattice_spacing(ow[1, q], d) * ihij, d))
            cf[0, q] = ow[1, q] * fi
            cf[1, q] = ow[0, q] * fj
        for q in range(nb):
            k = kb + q
            i = pi[k]
            j = pj[k]
            for a in range(d):
                gw = ff[k] * ee[a, k]       # grad_i W_ij = F e_ij; grad_j W_ji = -F e_ij
                grad[a, i] += cf[0, q] * gw
                grad[a, j] -= cf[1, q] * gw


@njit(cache=True)
def shifting_finish(k_s, k_ws, k_w, k_m, pi, pj, rr, ee, ff, h, omega, gh, gomega, u,
                    phase, umax, coef, grad, flag, v0, divr, surface, local, speed, dtag):
    """The interface flags, the wall-ghost part of grad, then v0 = u + du.

    With ``local`` (numerics.shifting_local_speed, docs/METHOD.md §3.3) the
    speed scale of du_i is U_i = max |u_j| over i and its same-phase
    neighbours (into ``speed``, squared first), instead of the phase's
    largest speed U_k: one fast particle (a gas jet squeezed under a roof)
    then no longer scales the shift of every particle of its phase.

    With ``surface`` (numerics.shifting_surface, docs/METHOD.md §3.3) the free
    surface is respected as the interface is: a particle whose position
    divergence divr_i (kernel_sums: ghosts included, of the step's first
    stage) is below VOID_DIVERGENCE d is at the surface, and it and its
    same-phase neighbours keep du = 0 (Sun et al. 2017 leave the surface
    particles unshifted and shift their neighbours only along it; here the
    band of one support keeps du = 0, so the surface is moved by the flow
    alone and the shift regularises the bulk and the wall rows)."""
    d = dtag.ndim
    n = u.shape[1]
    for i in range(n):
        flag[i] = 0
    # particles at the phase interface: no shifting
    for k in range(k_ws, k_m):          # other-phase ghosts, then mixed fluid pairs
        flag[pi[k]] = 1
        if k >= k_w:
            flag[pj[k]] = 1
    if surface:
        for i in range(n):              # 2: at the free surface
            if flag[i] == 0 and divr[i] < VOID_DIVERGENCE * d:
                flag[i] = 2
        for k in range(k_s):            # 3: a same-phase neighbour of one
            i = pi[k]
            j = pj[k]
            if flag[i] == 2 and flag[j] == 0:
                flag[j] = 3
            elif flag[j] == 2 and flag[i] == 0:
                flag[i] = 3
    for k in range(k_s, k_w):           # wall ghosts of either phase
        i = pi[k]
        g = pj[k]
        ihig = 1.0 / (0.5 * (h[i] + gh[g]))
        fi = tensile_factor(kernel_shape(rr[k] * ihig, d),
                            kernel_shape(lattice_spacing(omega[i], d) * ihig, d))
        for a in range(d):
            grad[a, i] += gomega[g] * fi * ff[k] * ee[a, k]
    if local:
        for i in range(n):
            speed[i] = _speed2(u, i, d)
        for k in range(k_s):            # U_i^2 = max |u_j|^2 over i's same-phase support
            i = pi[k]
            j = pj[k]
            sj = _speed2(u, j, d)
            si = _speed2(u, i, d)
            if sj > speed[i]:
                speed[i] = sj
            if si > speed[j]:
                speed[j] = si
    for i in range(n):
        for a in range(d):
            v0[a, i] = u[a, i]
        if flag[i] != 0:
            continue
        uk = np.sqrt(speed[i]) if local else umax[phase[i]]
        s = -coef * h[i] * uk
        m2 = 0.0
        for a in range(d):
            m2 += (s * grad[a, i]) ** 2
        cap = MAX_FRACTION * uk
        scale = 1.0
        if m2 > cap * cap:
            scale = cap / np.sqrt(m2)
        for a in range(d):
            v0[a, i] += scale * s * grad[a, i]
