"""An elastic structure coupled to the fluid: a co-rotational beam whose
surface is a layer of boundary particles (docs/METHOD.md §3.10).

The structure is the beam of physics/beam.py (co-rotational Euler–Bernoulli
frame elements, HRZ-lumped mass), its state (nodal displacements q, velocities
v, and the work W the fluid has done on it) a packed array ``y`` (3, n_dof)
integrated by the same Runge-Kutta stages as the particles (engine/rk.py
stage_state and rk_update on it), so that fluid and structure are coupled at
every stage:

    q' = v,   M v' = f_fluid(q, v) + f_weight - f_int(q),   W' = sum_b F_b . u_b

Boundary particles. The structure's cross-section is filled with particles on
the fluid's lattice spacing (volume omega_b, smoothing length h_b = eta *
spacing). Particle b is attached to two nodes (a, c) with weights (w_a, w_c)
and offsets (zeta, eta_b) along the nodes' tangent t_m and normal n_m (the
section rotates with the node, t_m = (cos phi_m, sin phi_m), phi_m = phi0_m +
theta_m, n_m = (-sin phi_m, cos phi_m)):

    x_b = sum_m w_m (X_m + zeta t_m + eta_b n_m)
    u_b = sum_m w_m (v_m + theta'_m (zeta n_m - eta_b t_m))

so its virtual work gives the nodal loads exactly: a force F on b puts w_m F
on node m's translations and w_m F . (zeta n_m - eta_b t_m) on its rotation;
the power the fluid puts into the structure is then sum_b F_b . u_b = f . v
(no energy created or lost in the transfer).

What a fluid-structure pair does (Zhang, Hu & Adams 2017, the Riemann-based
wall of SPHinXsys): the boundary particle carries the fluid particle's own
mirror state, rho_b = rho_i, p_b = p_i + rho_i g.(x_b - x_i) (hydrostatic, with
gravity), u_b . e = (2 u_wall - u_i) . e (the wall's velocity u_wall at b);
the acoustic Riemann problem between them has the contact state

    p* = p_mid + rho_i c_i (u_i - u_wall) . e,   u* = u_wall . e,   e = e_ib

(p_mid = p_i + rho_i g.(x_b - x_i)/2), and the pair terms are the wall
ghost's (physics/fluxes.py contact_loop): dq_i -= 2 w p* A, domega_i += 2 w
(u* e - v0_i).A, w = omega_i omega_b, A = F_ib e_ib; the structure gets the
reaction, F_b += 2 w p* A, so the pair conserves momentum exactly.

Pairs. At each build of the Verlet list, every fluid particle within 2 h_max
+ skin of a boundary particle is listed for it (``cand``); the list is exact
while the fluid and the structure have moved less than the skin allows (the
structure's largest displacement since the build is the stepper's wall
drift, engine/neighbours.py verlet_check).

2D only (a beam). Over MPI ranks each rank sums the pairs of its owned
particles, the driver all-reduces the boundary particles' forces at the
stage's force sync point (as the spring wall's), and every rank integrates
the same structure state.
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from sphimpact.physics.beam import NDOF, mass_matrix
from sphimpact.physics.eos import PMIN
from sphimpact.physics.kernels import SUPPORT, kernel_dwdr
from sphimpact.physics.riemann import acoustic_star

#: Rows of the structure state ``y`` (3, n_dof): displacements, velocities,
#: and in column 0 of the last row the work of the fluid on the structure.
Q, V, WORK = range(3)
#: Entries of ``coef``: EA, EI, the time-step limit, marker node, marker
#: offsets (zeta, eta) of the material point whose displacement is recorded.
EA, EI, DT_LIMIT, MARK_NODE, MARK_ZETA, MARK_ETA = range(6)
#: A candidate list overflow (``status[0]``): more fluid particles within
#: the cut of one boundary particle than ``cand`` holds (the run stops).
CAND_OVERFLOW = 1

#: The structure of a run, for the compiled stepper (empty arrays without the
#: effect): rest nodes ``X0`` (nn, 2) and tangent angles ``phi0`` (nn,);
#: element rest lengths ``L0`` and chord angles ``beta0`` (ne,); ``minv``
#: (n_dof,) the inverse lumped mass (0 on clamped dofs); ``fweight`` (n_dof,)
#: the structure's weight as nodal loads (0 without self-weight); ``coef``
#: as above; the state ``y`` (3, n_dof) at the step start, ``ks`` (n_stages,
#: 3, n_dof) the stage derivatives, ``ystage`` the stage state; boundary
#: particles: ``bnode`` (nb, 2) nodes, ``bweight`` (nb, 2) weights, ``boff``
#: (nb, 2) offsets (zeta, eta), ``bomega`` (nb,) volumes, ``bh`` (nb,)
#: smoothing lengths, ``xb``, ``ub`` (2, nb) positions and velocities at the
#: stage, ``fb`` (2, nb) the fluid's force on each, ``xb_build`` their
#: positions at the last list build; ``cand`` (nb, K) the listed fluid
#: particles of each, ``ncand`` (nb,) how many; ``fnode`` (n_dof,) the
#: fluid's nodal loads at the last stage; ``total`` (3,) its force (x, y)
#: and power at the last stage; ``status`` (1,).
Structure = namedtuple("Structure", ["X0", "phi0", "L0", "beta0", "minv", "fweight", "coef",
                                     "y", "ks", "ystage", "bnode", "bweight", "boff", "bomega",
                                     "bh", "xb", "ub", "fb", "xb_build", "cand", "ncand",
                                     "fnode", "total", "status"])


# ---------------------------------------------------------------------------
# Python side: the block of a run
# ---------------------------------------------------------------------------

def empty_structure():
    """The block of a run without a structure (typed like a real one)."""
    z2 = np.zeros((0, 2))
    zi = np.zeros((0, 2), np.int64)
    return Structure(z2, np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0),
                     np.zeros(6), np.zeros((3, 0)), np.zeros((0, 3, 0)), np.zeros((3, 0)), zi,
                     z2.copy(), z2.copy(), np.zeros(0), np.zeros(0), np.zeros((2, 0)),
                     np.zeros((2, 0)), np.zeros((2, 0)), np.zeros((2, 0)),
                     np.zeros((0, 1), np.int64), np.zeros(0, np.int64), np.zeros(0),
                     np.zeros(3), np.zeros(1, np.int64))


def section_particles(beam, width, spacing, below=0.0):
    """Boundary particles filling a straight beam's cross-section of
    ``width`` (its centreline the beam's chain of nodes), on rows and
    columns of about ``spacing``, plus ``below`` (m) of rigid section before
    node 0 (clamped into a wall: the fluid near the root sees a full kernel
    support). Returns (bnode (nb, 2), bweight (nb, 2), boff (nb, 2), bomega
    (nb,)), the particles ordered by rows along the beam."""
    L0 = beam.L0
    length = float(L0.sum())
    s_node = np.concatenate([[0.0], np.cumsum(L0)])
    ncol = max(1, int(round(width / spacing)))
    nrow = max(1, int(round(length / spacing)))
    nbel = int(round(below / spacing))
    ds, de = length / nrow, width / ncol
    eta = -0.5 * width + (np.arange(ncol) + 0.5) * de
    rows = []
    for k in range(-nbel, nrow):
        s = (k + 0.5) * ds
        if s < 0.0:                 # rigid with the clamped node 0
            rows.append((0, 1, 1.0, 0.0, s))
            continue
        e = min(int(np.searchsorted(s_node, s, side="right")) - 1, L0.size - 1)
        xi = (s - s_node[e]) / L0[e]
        rows.append((e, e + 1, 1.0 - xi, xi, 0.0))
    bnode, bw, boff = [], [], []
    for a, c, wa, wc, zeta in rows:
        for et in eta:
            bnode.append((a, c))
            bw.append((wa, wc))
            boff.append((zeta, et))
    nb = len(bnode)
    return (np.array(bnode, np.int64).reshape(nb, 2), np.array(bw, float).reshape(nb, 2),
            np.array(boff, float).reshape(nb, 2), np.full(nb, ds * de))


def structure_block(beam, width, spacing, eta_h, n_stages, cut, below=0.0, gravity=0.0,
                    marker=(None, 0.0, 0.0), dt_factor=1.2):
    """The :data:`Structure` of ``beam`` (physics/beam.Beam) with a section of
    ``width`` filled with boundary particles of about ``spacing``
    (:func:`section_particles`), h_b = eta_h * spacing; ``cut``: the largest
    pair distance a build must list (2 h_max + skin, with room for the
    fluid's compression), sizing the candidate lists; ``gravity`` (m/s^2,
    0: no self-weight) loads the structure with its weight along -y;
    ``marker`` (node, zeta, eta): the material point whose displacement is
    recorded (node None: the last); time-step limit dt_factor x the
    central-difference limit 2 / omega_max of the lumped beam (RK4 is stable
    to 2.83 / omega_max on oscillations)."""
    from sphimpact.physics.beam import critical_time_step
    nn = beam.n_nodes
    d0 = np.diff(beam.X0, axis=0)
    b0 = np.arctan2(d0[:, 1], d0[:, 0])
    phi0 = np.concatenate([[b0[0]], 0.5 * (b0[:-1] + b0[1:]), [b0[-1]]])
    m = np.diag(mass_matrix(beam, lumped=True)).copy()
    minv = np.where(m > 0, 1.0 / np.where(m > 0, m, 1.0), 0.0)
    minv[beam.fixed] = 0.0
    fweight = np.zeros(beam.n_dof)
    fweight[1::NDOF] = -gravity * m[1::NDOF]
    node = nn - 1 if marker[0] is None else int(marker[0])
    coef = np.array([beam.E * beam.A, beam.E * beam.I, dt_factor * critical_time_step(beam),
                     node, marker[1], marker[2]], dtype=float)
    bnode, bw, boff, bomega = section_particles(beam, width, spacing, below)
    nb = bnode.shape[0]
    # fluid particles within the cut of one boundary particle: the lattice
    # count in a disc of radius cut, doubled for compression and disorder
    kmax = int(np.ceil(2.0 * np.pi * (cut / spacing) ** 2)) + 16
    ndof = beam.n_dof
    return Structure(np.array(beam.X0, float), phi0, beam.L0.copy(), b0, minv, fweight, coef,
                     np.zeros((3, ndof)), np.zeros((n_stages, 3, ndof)), np.zeros((3, ndof)),
                     bnode, bw, boff, bomega, np.full(nb, eta_h * spacing), np.zeros((2, nb)),
                     np.zeros((2, nb)), np.zeros((2, nb)), np.full((2, nb), np.inf),
                     np.zeros((nb, kmax), np.int64), np.zeros(nb, np.int64), np.zeros(ndof),
                     np.zeros(3), np.zeros(1, np.int64))



# ---------------------------------------------------------------------------
# compiled pieces (engine/stepper.py)
# ---------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _element(st, q, e):
    """(l, cos beta, sin beta, theta_1,l, theta_2,l) of element e at q: its
    chord and the nodes' rotations relative to it (physics/beam.py)."""
    a = NDOF * e
    b = NDOF * (e + 1)
    dx = st.X0[e + 1, 0] + q[b] - st.X0[e, 0] - q[a]
    dy = st.X0[e + 1, 1] + q[b + 1] - st.X0[e, 1] - q[a + 1]
    l = np.sqrt(dx * dx + dy * dy)
    c = dx / l
    s = dy / l
    c0 = np.cos(st.beta0[e])
    s0 = np.sin(st.beta0[e])
    alpha = np.arctan2(c0 * s - s0 * c, c0 * c + s0 * s)   # beta - beta0, continuous
    t1 = q[a + 2] - alpha
    t2 = q[b + 2] - alpha
    return l, c, s, np.arctan2(np.sin(t1), np.cos(t1)), np.arctan2(np.sin(t2), np.cos(t2))


@njit(cache=True)
def internal_forces(st, q, f):
    """The co-rotational elements' internal nodal forces at q into f (n_dof,):
    physics/beam.py internal_forces without the tangent, as loops."""
    f[:] = 0.0
    ea = st.coef[EA]
    ei = st.coef[EI]
    for e in range(st.L0.shape[0]):
        l, c, s, t1, t2 = _element(st, q, e)
        L0 = st.L0[e]
        N = ea * (l - L0) / L0
        M1 = 2.0 * ei / L0 * (2.0 * t1 + t2)
        M2 = 2.0 * ei / L0 * (t1 + 2.0 * t2)
        # f_e = B^T (N, M1, M2): r = (-c, -s, 0, c, s, 0), z = (s, -c, 0, -s, c, 0)
        zm = (M1 + M2) / l
        a = NDOF * e
        b = a + NDOF
        f[a] += -c * N - s * zm
        f[a + 1] += -s * N + c * zm
        f[a + 2] += M1
        f[b] += c * N + s * zm
        f[b + 1] += s * N - c * zm
        f[b + 2] += M2


@njit(cache=True)
def place_particles(st, ys):
    """Boundary particle positions st.xb and velocities st.ub at the
    structure state ys (3, n_dof) (module docstring); returns their largest
    displacement since the last list build."""
    drift = 0.0
    for k in range(st.bnode.shape[0]):
        zeta = st.boff[k, 0]
        eb = st.boff[k, 1]
        x0 = 0.0
        x1 = 0.0
        u0 = 0.0
        u1 = 0.0
        for j in range(2):
            m = st.bnode[k, j]
            w = st.bweight[k, j]
            if w == 0.0:
                continue
            o = NDOF * m
            ph = st.phi0[m] + ys[Q, o + 2]
            tx = np.cos(ph)
            ty = np.sin(ph)
            om = ys[V, o + 2]
            x0 += w * (st.X0[m, 0] + ys[Q, o] + zeta * tx - eb * ty)
            x1 += w * (st.X0[m, 1] + ys[Q, o + 1] + zeta * ty + eb * tx)
            u0 += w * (ys[V, o] + om * (-zeta * ty - eb * tx))
            u1 += w * (ys[V, o + 1] + om * (zeta * tx - eb * ty))
        st.xb[0, k] = x0
        st.xb[1, k] = x1
        st.ub[0, k] = u0
        st.ub[1, k] = u1
        g = (x0 - st.xb_build[0, k]) ** 2 + (x1 - st.xb_build[1, k]) ** 2
        if g > drift:
            drift = g
    return np.sqrt(drift)


@njit(cache=True)
def list_pairs(st, x, n, cut):
    """For each boundary particle the fluid particles [0, n) closer than cut
    (st.cand, st.ncand), with the boundary positions of this build kept in
    st.xb_build. Overflow of a list: st.status[0] = CAND_OVERFLOW."""
    nb = st.bnode.shape[0]
    kmax = st.cand.shape[1]
    lo0 = np.inf
    lo1 = np.inf
    hi0 = -np.inf
    hi1 = -np.inf
    for k in range(nb):
        lo0 = min(lo0, st.xb[0, k])
        hi0 = max(hi0, st.xb[0, k])
        lo1 = min(lo1, st.xb[1, k])
        hi1 = max(hi1, st.xb[1, k])
        st.xb_build[0, k] = st.xb[0, k]
        st.xb_build[1, k] = st.xb[1, k]
        st.ncand[k] = 0
    c2 = cut * cut
    for i in range(n):
        xi = x[0, i]
        yi = x[1, i]
        if xi < lo0 - cut or xi > hi0 + cut or yi < lo1 - cut or yi > hi1 + cut:
            continue
        for k in range(nb):
            r2 = (st.xb[0, k] - xi) ** 2 + (st.xb[1, k] - yi) ** 2
            if r2 < c2:
                if st.ncand[k] < kmax:
                    st.cand[k, st.ncand[k]] = i
                    st.ncand[k] += 1
                else:
                    st.status[0] = CAND_OVERFLOW


@njit(cache=True)
def structure_pairs(st, x, omega, rho, u, p, c, h, v0, phase, eos, gvec, domega, dq, hydrostatic,
                    n_own):
    """The fluid-structure pairs of the owned particles i < n_own (module
    docstring): the fluid's terms into domega and dq, the reaction on each
    boundary particle into st.fb, and the total force and power into
    st.total (under MPI each rank's share: the driver sums them over the
    ranks). Returns the pairs inside the support."""
    npair = 0
    st.fb[:] = 0.0
    fx = 0.0
    fy = 0.0
    power = 0.0
    for k in range(st.bnode.shape[0]):
        xbk = st.xb[0, k]
        ybk = st.xb[1, k]
        uw0 = st.ub[0, k]
        uw1 = st.ub[1, k]
        fbx = 0.0
        fby = 0.0
        for jc in range(st.ncand[k]):
            i = st.cand[k, jc]
            if i >= n_own:
                continue
            rx = xbk - x[0, i]
            ry = ybk - x[1, i]
            r2 = rx * rx + ry * ry
            hij = 0.5 * (h[i] + st.bh[k])
            rc = SUPPORT * hij
            if r2 >= rc * rc or r2 == 0.0:
                continue
            npair += 1
            r = np.sqrt(r2)
            ex = rx / r
            ey = ry / r
            fk = kernel_dwdr(r, hij, 2)
            pm = p[i]
            if hydrostatic:
                pm += 0.5 * rho[i] * (gvec[0] * rx + gvec[1] * ry)
            uln = u[0, i] * ex + u[1, i] * ey
            uwn = uw0 * ex + uw1 * ey
            ps, us, _, _ = acoustic_star(rho[i], uln, pm, c[i], rho[i], 2.0 * uwn - uln, pm, c[i])
            pc = eos[phase[i], PMIN]
            if ps < pc:
                ps = pc
            w = omega[i] * st.bomega[k]
            gx = 2.0 * w * ps * fk * ex
            gy = 2.0 * w * ps * fk * ey
            dq[0, i] -= gx
            dq[1, i] -= gy
            fbx += gx
            fby += gy
            domega[i] += 2.0 * w * fk * ((us * ex - v0[0, i]) * ex + (us * ey - v0[1, i]) * ey)
        st.fb[0, k] = fbx
        st.fb[1, k] = fby
        fx += fbx
        fy += fby
        power += fbx * uw0 + fby * uw1
    st.total[0] = fx
    st.total[1] = fy
    st.total[2] = power
    return npair


@njit(cache=True)
def structure_derivative(st, ys, out):
    """d/dt of the structure state ys into out (3, n_dof) under the boundary
    particles' forces st.fb (module docstring): nodal loads by virtual work,
    the lumped-mass acceleration of the free dofs, the fluid's power."""
    fn = st.fnode
    fn[:] = 0.0
    for k in range(st.bnode.shape[0]):
        zeta = st.boff[k, 0]
        eb = st.boff[k, 1]
        fx = st.fb[0, k]
        fy = st.fb[1, k]
        for j in range(2):
            m = st.bnode[k, j]
            w = st.bweight[k, j]
            if w == 0.0:
                continue
            o = NDOF * m
            ph = st.phi0[m] + ys[Q, o + 2]
            tx = np.cos(ph)
            ty = np.sin(ph)
            fn[o] += w * fx
            fn[o + 1] += w * fy
            # d x_b / d theta_m = w (zeta n_m - eta t_m)
            fn[o + 2] += w * (fx * (-zeta * ty - eb * tx) + fy * (zeta * tx - eb * ty))
    out[Q] = ys[V]
    internal_forces(st, ys[Q], out[V])      # (f_int, then the acceleration in place)
    for o in range(out.shape[1]):
        out[V, o] = st.minv[o] * (fn[o] + st.fweight[o] - out[V, o])
        out[WORK, o] = 0.0
    out[WORK, 0] = st.total[2]


@njit(cache=True)
def structure_time_step(dt, st):
    """The effect's time-step limit (coef DT_LIMIT: the beam's explicit
    stability limit, computed once at assembly)."""
    return min(dt, st.coef[DT_LIMIT])


@njit(cache=True)
def record_structure(st, col, k):
    """The effect's diagnostics columns into col[k:k+7] at the step's end
    state st.y: the marker's displacement (x, y); the fluid's force on the
    structure (x, y, last stage); the fluid's work; the structure's kinetic
    and strain energy."""
    y = st.y
    m = int(st.coef[MARK_NODE])
    o = NDOF * m
    zeta = st.coef[MARK_ZETA]
    eb = st.coef[MARK_ETA]
    ph = st.phi0[m] + y[Q, o + 2]
    p0 = st.phi0[m]
    col[k] = y[Q, o] + zeta * (np.cos(ph) - np.cos(p0)) - eb * (np.sin(ph) - np.sin(p0))
    col[k + 1] = y[Q, o + 1] + zeta * (np.sin(ph) - np.sin(p0)) + eb * (np.cos(ph) - np.cos(p0))
    col[k + 2] = st.total[0]
    col[k + 3] = st.total[1]
    col[k + 4] = y[WORK, 0]
    kin = 0.0
    for j in range(y.shape[1]):
        if st.minv[j] > 0.0:
            kin += 0.5 * y[V, j] * y[V, j] / st.minv[j]
    col[k + 5] = kin
    col[k + 6] = strain_energy_compiled(st, y[Q])


@njit(cache=True)
def strain_energy_compiled(st, q):
    """The elements' strain energy at q (physics/beam.py strain_energy):
    EA u_l^2 / (2 L0) + (2 EI / L0)(t1^2 + t1 t2 + t2^2)."""
    en = 0.0
    for e in range(st.L0.shape[0]):
        l, _, _, t1, t2 = _element(st, q, e)
        L0 = st.L0[e]
        en += (0.5 * st.coef[EA] * (l - L0) ** 2 / L0
               + 2.0 * st.coef[EI] / L0 * (t1 * t1 + t1 * t2 + t2 * t2))
    return en


def engine_structure(scene, setup, active, n_stages, eta):
    """The :data:`Structure` of a scene for the engine (empty without the
    effect): the case's beam (setup.structure) with the effect's keys, its
    section filled with boundary particles on the scene's spacing."""
    from sphimpact.engine.neighbours import VERLET_SKIN
    from sphimpact.physics.effects import key_value
    if not active:
        return empty_structure()
    spec = setup.structure
    dx = float(scene.data["numerics"]["dx"])
    h = eta * dx
    cut = (SUPPORT + VERLET_SKIN) * h * 1.1      # 2 h_max + skin, h up to 10 % above rest
    g = float(scene.data["scene"]["gravity"]) if key_value(scene, "structure.self_weight") else 0.0
    return structure_block(spec["beam"], spec["width"], dx, eta, n_stages, cut,
                           below=spec.get("below", 0.0), gravity=g,
                           marker=spec.get("marker", (None, 0.0, 0.0)))
