"""An elastic wall panel: a clamped plate section of a wall, moved by the
fluid (docs/METHOD.md §3.11; the hydro-elastic question of containment walls).

The panel is the part s0 < s < s1 of a wall (s: the coordinate along the
wall's tangent axis), a plate strip clamped at both ends, of thickness t,
Young's modulus E and density rho_s (per unit depth: EI = E t^3 / 12, mass
rho_s t per length). Its deflection w(s, t) along the wall's inward normal n
(w > 0: into the fluid) is a sum of the clamped-clamped Euler-Bernoulli modes,

    w = sum_k a_k(t) phi_k(xi),   xi = (s - s0) / L,  L = s1 - s0,
    phi_k = cosh b xi - cos b xi - sigma_k (sinh b xi - sin b xi),  b = beta_k,
    cos beta cosh beta = 1,  sigma_k = (cosh b - cos b) / (sinh b - sin b),

normalised to int_0^1 phi_k^2 dxi = 1, so that each mode is an oscillator

    m a_k'' + c_k a_k' + m omega_k^2 a_k = Q_k,   m = rho_s t L,
    omega_k = beta_k^2 sqrt(EI / (rho_s t L^4)),  c_k = 2 zeta m omega_k,

with the generalised force Q_k = sum_g (F_g . n) phi_k(xi_g) + p_back L int
phi_k dxi: the fluid's, over the wall ghosts g of the panel (F_g the force of
the pairs with ghost g on the wall, the reaction of the momentum they give the
fluid, physics/fluxes.py contact loop; xi_g at the ghost's source particle),
and the pressure p_back behind the panel (default the scene's p0: at rest the
panel is unloaded), so that it deflects under p - p_back.

Geometrically linear (the deflection of a containment wall, millimetres to
centimetres, is a small fraction of the particle spacing): the ghosts stay
mirrored in the rigid plane, and a ghost of the panel carries the panel's
local velocity, u_g = u_j - 2((u_j - w'(xi_j) n) . n) n (the rigid mirror's
u_g plus 2 w' n): the contact state of a wall pair then moves with the panel,
u* . n = w', and the fluid's volume changes as if the wall moved (the
transpiration condition of linear hydro-elasticity). The power the fluid puts
into the panel, sum_g (F_g . n) w'(xi_g) = sum_k Q_k a_k', is exactly what the
modal loads do (the same phi_k in the velocity and in the load).

The panel's state (a_k, a_k', and in column 0 of the last row the fluid's
work on it) is a packed array (3, K) integrated by the same Runge-Kutta
stages as the particles (engine/rk.py), as the spring wall's
(physics/spring_wall.py). Over MPI ranks each rank sums its owned pairs' Q_k
and the driver all-reduces them at the stage's force sync point.
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from sphimpact.physics.kernels import SUPPORT
from sphimpact.physics.walls import WALL_NORMAL, WALL_POINT

#: Rows of the panel state ``y`` (3, K): modal amplitudes, their rates, and in
#: column 0 of the last row the work of the fluid on the panel (J per unit depth).
A, ADOT, WORK = range(3)
#: Entries of ``coef``: s0, s1 (the span along the wall's tangent axis), that
#: axis, the modes' time-step limit, the damping ratio, the modal mass, the
#: mass per area rho_s t, the back pressure.
S0, S1, TAN_AXIS, DT_LIMIT, ZETA, MASS, AREAL_MASS, PBACK = range(8)
#: Points along the span where the largest deflection is sought (record).
SPAN_SAMPLES = 41

#: The wall panel of a run, for the compiled stepper (empty arrays without the
#: effect): ``row`` (1,) the wall's row in the wall table; ``coef`` as above;
#: ``beta``, ``sigma``, ``oms`` (1 - sigma), ``norm`` (K,) the modes (phi_k times norm_k has unit
#: mean square), ``omega`` (K,) their angular frequencies; the state ``y``
#: (3, K) at the step start, ``ks`` (n_stages, 3, K), ``ystage``; ``q`` (K,)
#: the fluid's generalised forces of the last stage, ``qback`` (K,) those of
#: the back pressure, ``pint`` (K,) L int phi_k dxi; ``total`` (2,) the fluid's
#: normal force on the panel (N per unit depth) and its power at the last stage.
Panel = namedtuple("Panel", ["row", "coef", "beta", "sigma", "oms", "norm", "omega", "y",
                             "ks", "ystage", "q", "qback", "pint", "total"])


# ---------------------------------------------------------------------------
# the modes (Python side, and the reference of the tests)
# ---------------------------------------------------------------------------

def clamped_roots(n_modes: int) -> np.ndarray:
    """The first roots beta_k of cos(beta) cosh(beta) = 1, beta > 0 (4.7300,
    7.8532, 10.9956, ...), by Brent's method on each bracket around (k + 1/2) pi."""
    from scipy.optimize import brentq
    f = lambda b: np.cos(b) * np.cosh(b) - 1.0          # noqa: E731
    return np.array([brentq(f, (k + 1.5) * np.pi - 0.5, (k + 1.5) * np.pi + 0.5, xtol=1e-14)
                     for k in range(n_modes)])


def one_minus_sigma(beta):
    """1 - sigma_k without cancellation: (cos b - sin b - e^-b) / (sinh b - sin b)."""
    beta = np.asarray(beta, float)
    return (np.cos(beta) - np.sin(beta) - np.exp(-beta)) / (np.sinh(beta) - np.sin(beta))


def mode_shapes(beta, xi):
    """phi_k(xi) (K, len(xi)), unnormalised, and sigma_k (numpy). The hyperbolic
    part is evaluated as (e^(b xi) (1 - sigma) + e^(-b xi) (1 + sigma)) / 2:
    cosh - sigma sinh cancels to O(1) from O(e^b) terms otherwise."""
    beta = np.asarray(beta, float)
    oms = one_minus_sigma(beta)[:, None]
    sigma = 1.0 - oms
    b = beta[:, None]
    xi = np.asarray(xi, float)[None, :]
    return (0.5 * (np.exp(b * xi) * oms + np.exp(-b * xi) * (1.0 + sigma)) - np.cos(b * xi)
            + sigma * np.sin(b * xi)), sigma[:, 0]


def panel_block(row, s0, s1, tan_axis, thickness, E, rho_s, n_modes, n_stages, zeta=0.0,
                p_back=0.0, dt_factor=1.0):
    """The :data:`Panel` of wall ``row`` over s0 < s < s1 along axis
    ``tan_axis`` (row None: the empty block). The time-step limit is
    dt_factor / omega_K of the highest mode: RK4 is stable to 2.83 / omega on
    an undamped oscillator but damps it by |R(i omega dt)| per step, 0.99391 at
    omega dt = 1 (0.51 at 2.5), so the retained modes are resolved."""
    if row is None:
        z = np.zeros(0)
        return Panel(np.zeros(0, np.int64), np.zeros(8), z, z.copy(), z.copy(), z.copy(),
                     z.copy(), np.zeros((3, 0)), np.zeros((0, 3, 0)), np.zeros((3, 0)), z.copy(),
                     z.copy(), z.copy(), np.zeros(2))
    L = float(s1 - s0)
    beta = clamped_roots(n_modes)
    xg, wg = np.polynomial.legendre.leggauss(64)
    xi = 0.5 * (xg + 1.0)
    phi, sigma = mode_shapes(beta, xi)
    norm = 1.0 / np.sqrt(0.5 * (phi ** 2 * wg).sum(axis=1))
    EI = E * thickness ** 3 / 12.0
    mass = rho_s * thickness * L
    omega = beta ** 2 * np.sqrt(EI / (rho_s * thickness * L ** 4))
    coef = np.array([s0, s1, tan_axis, dt_factor / omega.max(), zeta, mass, rho_s * thickness,
                     p_back], dtype=float)
    pint = L * norm * 0.5 * (phi * wg).sum(axis=1)
    return Panel(np.array([row], np.int64), coef, beta, sigma, one_minus_sigma(beta), norm, omega,
                 np.zeros((3, n_modes)), np.zeros((n_stages, 3, n_modes)),
                 np.zeros((3, n_modes)), np.zeros(n_modes), p_back * pint, pint, np.zeros(2))


def engine_panel(scene, setup, active, n_stages):
    """The :data:`Panel` of a scene (empty without the effect)."""
    from sphimpact.physics.effects import key_value
    from sphimpact.physics.wall_motion import axis_wall
    if not active:
        return panel_block(None, 0, 0, 0, 0, 0, 0, 0, 0)
    from sphimpact.errors import InputError
    row, axis = axis_wall(setup, key_value(scene, "panel.wall"), "panel.wall")
    tan = 1 - axis                                      # 2D: the other axis
    kv = lambda k: float(key_value(scene, f"panel.{k}"))   # noqa: E731
    lo, hi = float(setup.domain_lo[tan]), float(setup.domain_hi[tan])
    if not lo <= kv("bottom") < kv("top") <= hi:
        raise InputError("panel.bottom", f"the panel's span [{kv('bottom'):g}, {kv('top'):g}] m "
                                         f"must lie on the wall, within [{lo:g}, {hi:g}] m")
    p_back = kv("back_pressure")
    if not np.isfinite(p_back):
        p_back = float(setup.p0)                        # default: the scene's p0
    return panel_block(row, kv("bottom"), kv("top"), tan, kv("thickness"), kv("youngs_modulus"),
                       kv("density"), int(kv("modes")), n_stages, kv("damping_ratio"), p_back)


# ---------------------------------------------------------------------------
# compiled pieces (engine/stepper.py)
# ---------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _phi(pn, k, xi):
    """The normalised mode k at xi (as mode_shapes, without cancellation)."""
    b = pn.beta[k]
    sg = pn.sigma[k]
    om = pn.oms[k]
    return pn.norm[k] * (0.5 * (np.exp(b * xi) * om + np.exp(-b * xi) * (1.0 + sg))
                         - np.cos(b * xi) + sg * np.sin(b * xi))


@njit(cache=True)
def _xi(pn, s):
    """xi of a point at s along the tangent axis; -1 outside the span."""
    if s <= pn.coef[S0] or s >= pn.coef[S1]:
        return -1.0
    return (s - pn.coef[S0]) / (pn.coef[S1] - pn.coef[S0])


@njit(cache=True)
def panel_rate(pn, ys, xi):
    """w'(xi) of the panel state ys."""
    w = 0.0
    for k in range(pn.beta.shape[0]):
        w += ys[ADOT, k] * _phi(pn, k, xi)
    return w


@njit(cache=True)
def _ghost_xi(pn, nl, x, g):
    """xi of ghost g if it is one of the panel's (active, mirrored in the
    panel's wall only, its source inside the span), else -1."""
    if nl.g_active[g] == 0 or nl.g_walls[g, 0] != pn.row[0] or nl.g_walls[g, 1] >= 0:
        return -1.0
    return _xi(pn, x[int(pn.coef[TAN_AXIS]), nl.g_src[g]])


@njit(cache=True)
def panel_ghosts(pn, ys, nl, x, walls):
    """The panel's ghosts (active, mirrored in the panel's wall only, their
    source inside the span) carry the panel's velocity: g_u and g_v0 += 2 w' n
    (module docstring). Call after each update_ghosts."""
    row = pn.row[0]
    d = x.shape[0]
    for g in range(nl.g_src.shape[0]):
        xi = _ghost_xi(pn, nl, x, g)
        if xi < 0.0:
            continue
        wdot = 2.0 * panel_rate(pn, ys, xi)
        for a in range(d):
            nrm = walls[row, WALL_NORMAL, a]
            nl.g_u[a, g] += wdot * nrm
            nl.g_v0[a, g] += wdot * nrm


@njit(cache=True)
def panel_loads(pn, ys, nl, x, walls, fg):
    """The generalised forces pn.q of the per-ghost wall forces fg (d, n_ghost)
    of the panel's ghosts, and pn.total (the normal force, its power)."""
    row = pn.row[0]
    d = x.shape[0]
    pn.q[:] = 0.0
    fn_sum = 0.0
    power = 0.0
    for g in range(nl.g_src.shape[0]):
        xi = _ghost_xi(pn, nl, x, g)
        if xi < 0.0:
            continue
        fn = 0.0
        for a in range(d):
            fn += fg[a, g] * walls[row, WALL_NORMAL, a]
        if fn == 0.0:
            continue
        for k in range(pn.beta.shape[0]):
            pn.q[k] += fn * _phi(pn, k, xi)
        fn_sum += fn
        power += fn * panel_rate(pn, ys, xi)
    pn.total[0] = fn_sum
    pn.total[1] = power


@njit(cache=True)
def panel_derivative(pn, ys, out):
    """d/dt of the panel state ys into out (3, K) under the fluid's loads pn.q
    (summed over the ranks) and the back pressure's pn.qback (module docstring)."""
    m = pn.coef[MASS]
    zeta = pn.coef[ZETA]
    for k in range(pn.beta.shape[0]):
        om = pn.omega[k]
        out[A, k] = ys[ADOT, k]
        out[ADOT, k] = ((pn.q[k] + pn.qback[k]) / m - 2.0 * zeta * om * ys[ADOT, k]
                        - om * om * ys[A, k])
        out[WORK, k] = 0.0
    # the fluid's power (with its modal loads of this stage: sum_k Q_k a_k')
    pw = 0.0
    for k in range(pn.beta.shape[0]):
        pw += pn.q[k] * ys[ADOT, k]
    out[WORK, 0] = pw


@njit(cache=True)
def panel_time_step(dt, pn, walls, x, rho, c, h, n):
    """The effect's time-step limits: dt <= 1 / omega_K (coef DT_LIMIT), and
    dt <= rho_s t / max(rho c) over the particles within a kernel support of
    the panel (the contact pressure's stiffness in the panel's velocity, dp*/dw'
    = rho c, damps its motion at the rate rho c / (rho_s t): a light panel
    against a stiff fluid, the added-mass limit of the spring wall,
    physics/spring_wall.py)."""
    dt = min(dt, pn.coef[DT_LIMIT])
    row = pn.row[0]
    tan = int(pn.coef[TAN_AXIS])
    d = x.shape[0]
    zmax = 0.0
    for i in range(n):
        if _xi(pn, x[tan, i]) < 0.0:
            continue
        dist = 0.0
        for a in range(d):
            dist += (x[a, i] - walls[row, WALL_POINT, a]) * walls[row, WALL_NORMAL, a]
        if dist < SUPPORT * h[i]:
            z = rho[i] * c[i]
            if z > zmax:
                zmax = z
    if zmax > 0.0:
        dt = min(dt, pn.coef[AREAL_MASS] / zmax)
    return dt


@njit(cache=True)
def record_panel(pn, col, k):
    """The effect's columns into col[k:k+5] at the step's end state: the
    mid-span deflection, the deflection of largest magnitude along the span
    (signed), the fluid's normal force on the panel (last stage), the fluid's
    work, the panel's mechanical energy (kinetic + strain - p_back int w ds,
    the back pressure's potential: its rate is the fluid's power)."""
    y = pn.y
    K = pn.beta.shape[0]
    wmid = 0.0
    for j in range(K):
        wmid += y[A, j] * _phi(pn, j, 0.5)
    wbig = 0.0
    for s in range(1, SPAN_SAMPLES - 1):
        xi = s / (SPAN_SAMPLES - 1.0)
        w = 0.0
        for j in range(K):
            w += y[A, j] * _phi(pn, j, xi)
        if abs(w) > abs(wbig):
            wbig = w
    m = pn.coef[MASS]
    en = 0.0
    for j in range(K):
        en += 0.5 * m * (y[ADOT, j] ** 2 + (pn.omega[j] * y[A, j]) ** 2) - pn.qback[j] * y[A, j]
    col[k] = wmid
    col[k + 1] = wbig
    col[k + 2] = pn.total[0]
    col[k + 3] = y[WORK, 0]
    col[k + 4] = en
