"""A geometrically nonlinear 2D beam: co-rotational Euler–Bernoulli frame
elements (docs/METHOD.md §3.9; Crisfield 1991, Non-linear Finite Element
Analysis of Solids and Structures, vol. 1, §7.3; Battini & Pacoste 2002).

The structure of the hydro-elastic issue, validated alone first. A beam is a
chain of nodes with displacements (u, v) and rotation theta; each element is
linear in a frame that follows its chord (the co-rotational frame), so large
rotations with small strains are exact in the limit of fine elements. Per
element, with the initial chord length L0 and angle beta0, the current chord
length l and angle beta:

    u_l = l - L0,   theta_1,l = theta_1 - (beta - beta0),   theta_2,l likewise
    N = EA u_l / L0,   [M1, M2] = (2 EI / L0) [[2, 1], [1, 2]] [theta_1,l, theta_2,l]
    f_int = B^T [N, M1, M2]
    K_t = B^T K_l B + z z^T N / l + (r z^T + z r^T) (M1 + M2) / l^2

with r = (-c, -s, 0, c, s, 0), z = (s, -c, 0, -s, c, 0), c, s = cos beta, sin beta,
and B = d(u_l, theta_1,l, theta_2,l)/dq the rows (r; e_3 - z/l; e_6 - z/l), as
d l / dq = r and d beta / dq = z / l. The rigid rotation beta - beta0 is taken from the sine
and cosine of the chord, so it is continuous through +-pi.

Mass: consistent (the linear beam's, Przemieniecki 1968) for eigenfrequencies,
or lumped (the HRZ diagonal of the consistent matrix, Hinton, Rock & Zienkiewicz
1976: rho A L0 / 2 per node and direction, rotary rho A L0^3 / 78) for the
explicit central-difference integrator :func:`integrate`, which is what an
explicit fluid coupling steps with.

Units per unit depth in 2D: E (Pa), the section's area A = thickness (m^2/m)
and second moment I = thickness^3 / 12 (m^4/m), density rho_s (kg/m^3), loads
in N/m (per unit depth).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Degrees of freedom per node: u, v, theta.
NDOF = 3


@dataclass
class Beam:
    """Nodes X0 (n, 2) at rest, chained 0-1-...-(n-1); E (Pa), A (m^2 per
    unit depth), I (m^4 per unit depth), rho (kg/m^3); ``fixed``: the
    constrained degrees of freedom (node * 3 + component)."""
    X0: np.ndarray
    E: float
    A: float
    I: float
    rho: float
    fixed: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    @property
    def n_nodes(self) -> int:
        return self.X0.shape[0]

    @property
    def n_dof(self) -> int:
        return NDOF * self.n_nodes

    @property
    def free(self) -> np.ndarray:
        return np.setdiff1d(np.arange(self.n_dof), self.fixed)

    @property
    def L0(self) -> np.ndarray:
        return np.linalg.norm(np.diff(self.X0, axis=0), axis=1)

    @property
    def beta0(self) -> np.ndarray:
        d = np.diff(self.X0, axis=0)
        return np.arctan2(d[:, 1], d[:, 0])


def cantilever(length, n_elements, E, thickness, rho, angle=np.pi / 2, root=(0.0, 0.0)):
    """A straight cantilever of ``length`` from ``root`` at ``angle`` (rad; pi/2:
    upright), clamped at node 0; a plate strip per unit depth of
    ``thickness`` (A = t, I = t^3 / 12)."""
    s = np.linspace(0.0, length, n_elements + 1)
    X0 = np.asarray(root, float) + np.outer(s, [np.cos(angle), np.sin(angle)])
    return Beam(X0, float(E), float(thickness), float(thickness) ** 3 / 12.0, float(rho),
                np.array([0, 1, 2], np.int64))


def _dofs(beam):
    """(n_el, 6) global dof indices of each element."""
    e = np.arange(beam.n_nodes - 1)
    return np.concatenate([NDOF * e[:, None] + np.arange(3), NDOF * (e[:, None] + 1)
                           + np.arange(3)], axis=1)


def internal_forces(beam: Beam, q: np.ndarray, tangent=True):
    """(f_int (n_dof,), K_t (n_dof, n_dof) or None, element forces (N, M1, M2)
    (n_el, 3)) at the displacements q (n_dof,)."""
    dofs = _dofs(beam)
    X = beam.X0 + q.reshape(-1, NDOF)[:, :2]
    d = np.diff(X, axis=0)
    l = np.linalg.norm(d, axis=1)
    c, s = d[:, 0] / l, d[:, 1] / l
    L0, b0 = beam.L0, beam.beta0
    # rigid rotation beta - beta0 from sin/cos (continuous through +-pi)
    c0, s0 = np.cos(b0), np.sin(b0)
    alpha = np.arctan2(c0 * s - s0 * c, c0 * c + s0 * s)
    th = q.reshape(-1, NDOF)[:, 2]
    t1 = _wrap(th[:-1] - alpha)
    t2 = _wrap(th[1:] - alpha)
    ul = l - L0
    EA, EI = beam.E * beam.A, beam.E * beam.I
    N = EA * ul / L0
    M1 = 2.0 * EI / L0 * (2.0 * t1 + t2)
    M2 = 2.0 * EI / L0 * (t1 + 2.0 * t2)
    ne = l.size
    z6 = np.zeros(ne)
    r = np.stack([-c, -s, z6, c, s, z6], axis=1)
    z = np.stack([s, -c, z6, -s, c, z6], axis=1)
    B = np.empty((ne, 3, 6))
    B[:, 0] = r
    B[:, 1] = -z / l[:, None]       # d theta_l / dq = e_theta - d beta / dq, d beta / dq = z / l
    B[:, 2] = -z / l[:, None]
    B[:, 1, 2] += 1.0
    B[:, 2, 5] += 1.0
    fl = np.stack([N, M1, M2], axis=1)
    fe = np.einsum("eij,ei->ej", B, fl)
    f = np.zeros(beam.n_dof)
    np.add.at(f, dofs, fe)
    if not tangent:
        return f, None, fl
    kl = np.zeros((ne, 3, 3))
    kl[:, 0, 0] = EA / L0
    kl[:, 1, 1] = kl[:, 2, 2] = 4.0 * EI / L0
    kl[:, 1, 2] = kl[:, 2, 1] = 2.0 * EI / L0
    ke = np.einsum("eai,eab,ebj->eij", B, kl, B)
    ke += np.einsum("ei,ej->eij", z, z) * (N / l)[:, None, None]
    rz = np.einsum("ei,ej->eij", r, z)
    ke += (rz + rz.transpose(0, 2, 1)) * ((M1 + M2) / l ** 2)[:, None, None]
    K = np.zeros((beam.n_dof, beam.n_dof))
    np.add.at(K, (dofs[:, :, None], dofs[:, None, :]), ke)
    return f, K, fl


def _wrap(a):
    """An angle in (-pi, pi]."""
    return np.arctan2(np.sin(a), np.cos(a))


def mass_matrix(beam: Beam, lumped=False) -> np.ndarray:
    """The consistent mass matrix of the linear beam elements in the rest frame
    (axial + bending, Przemieniecki 1968), or its lumped (HRZ) diagonal."""
    L0, b0 = beam.L0, beam.beta0
    m = beam.rho * beam.A * L0
    ne = L0.size
    me = np.zeros((ne, 6, 6))
    # local dofs (u1, w1, t1, u2, w2, t2): axial m/6 [[2, 1], [1, 2]], bending m/420 [...]
    me[:, 0, 0] = me[:, 3, 3] = m / 3.0
    me[:, 0, 3] = me[:, 3, 0] = m / 6.0
    bend = np.array([[156, 22, 54, -13], [22, 4, 13, -3], [54, 13, 156, -22],
                     [-13, -3, -22, 4]], float)      # x L0 per rotation index
    idx = [1, 2, 4, 5]
    for a in range(4):
        for b in range(4):
            la = (L0 if idx[a] in (2, 5) else 1.0) * (L0 if idx[b] in (2, 5) else 1.0)
            me[:, idx[a], idx[b]] = m / 420.0 * bend[a, b] * la
    if lumped:
        # HRZ: the diagonal scaled so that each direction keeps the element's mass
        diag = np.einsum("eii->ei", me)
        trans = diag[:, [0, 3]].sum(axis=1)
        me_l = np.zeros_like(me)
        for k in (0, 3):
            me_l[:, k, k] = diag[:, k] * m / trans
        wt = diag[:, [1, 4]].sum(axis=1)
        for k in (1, 2, 4, 5):
            me_l[:, k, k] = diag[:, k] * m / wt
        me = me_l
    # rotate the translations to the global frame: T = diag(R, 1, R, 1)
    c, s = np.cos(b0), np.sin(b0)
    T = np.zeros((ne, 6, 6))
    for o in (0, 3):
        T[:, o, o] = c
        T[:, o, o + 1] = s
        T[:, o + 1, o] = -s
        T[:, o + 1, o + 1] = c
        T[:, o + 2, o + 2] = 1.0
    mg = np.einsum("eai,eab,ebj->eij", T, me, T)
    dofs = _dofs(beam)
    M = np.zeros((beam.n_dof, beam.n_dof))
    np.add.at(M, (dofs[:, :, None], dofs[:, None, :]), mg)
    return M


def eigenfrequencies(beam: Beam, n=3, lumped=False) -> np.ndarray:
    """The n lowest angular eigenfrequencies (rad/s) about the rest state."""
    from scipy.linalg import eigh
    _, K, _ = internal_forces(beam, np.zeros(beam.n_dof))
    M = mass_matrix(beam, lumped)
    fr = beam.free
    w2 = eigh(K[np.ix_(fr, fr)], M[np.ix_(fr, fr)], eigvals_only=True, subset_by_index=[0, n - 1])
    return np.sqrt(np.maximum(w2, 0.0))


def static_solve(beam: Beam, load, n_steps=10, tol=1e-8, max_iter=50):
    """Displacements under the external load vector ``load`` (n_dof,; a
    callable load(q) for a follower load), applied in n_steps equal
    increments, each converged by Newton (residual below tol of the load, or
    an increment below 1e-13 of the beam's length: round-off).
    Returns q (n_dof,)."""
    fr = beam.free
    q = np.zeros(beam.n_dof)
    size = float(np.sum(beam.L0))
    for k in range(1, n_steps + 1):
        lam = k / n_steps
        for _ in range(max_iter):
            fext = lam * (load(q) if callable(load) else np.asarray(load, float))
            f, K, _ = internal_forces(beam, q)
            res = (fext - f)[fr]
            if np.linalg.norm(res) <= tol * max(np.linalg.norm(fext[fr]), 1e-300):
                break
            dq = np.linalg.solve(K[np.ix_(fr, fr)], res)
            q[fr] += dq
            if np.linalg.norm(dq) <= 1e-13 * size:     # at round-off (a tiny load)
                break
        else:
            raise RuntimeError(f"beam Newton did not converge at load step {k}/{n_steps}")
    return q


def critical_time_step(beam: Beam) -> float:
    """2 / omega_max of the lumped system: the central-difference limit."""
    from scipy.linalg import eigh
    _, K, _ = internal_forces(beam, np.zeros(beam.n_dof))
    m = np.diag(mass_matrix(beam, lumped=True))
    fr = beam.free
    w2 = eigh(K[np.ix_(fr, fr)] / np.sqrt(np.outer(m[fr], m[fr])), eigvals_only=True)
    return 2.0 / np.sqrt(w2.max())


def integrate(beam: Beam, q0, v0, t_end, dt, load=None, damping=0.0, every=1):
    """Explicit central differences (velocity Verlet) with the lumped mass:
    M a = f_ext(t, q) - f_int(q) - damping M v. Returns (t, q, v) sampled
    every ``every`` steps. ``load(t, q)``: external nodal forces (None: free)."""
    m = np.diag(mass_matrix(beam, lumped=True)).copy()
    fr = beam.free
    q = np.array(q0, float)
    v = np.array(v0, float)
    nsteps = int(np.ceil(t_end / dt - 1e-12))
    dt = t_end / nsteps

    def acc(t, q, v):
        f, _, _ = internal_forces(beam, q, tangent=False)
        fext = load(t, q) if load is not None else 0.0
        a = np.zeros_like(q)
        a[fr] = (fext - f)[fr] / m[fr] - damping * v[fr]
        return a

    a = acc(0.0, q, v)
    ts, qs, vs = [0.0], [q.copy()], [v.copy()]
    for k in range(1, nsteps + 1):
        vh = v + 0.5 * dt * a
        q = q + dt * vh
        a = acc(k * dt, q, vh)
        v = vh + 0.5 * dt * a
        if k % every == 0 or k == nsteps:
            ts.append(k * dt)
            qs.append(q.copy())
            vs.append(v.copy())
    return np.array(ts), np.array(qs), np.array(vs)


def strain_energy(beam: Beam, q) -> float:
    """Elastic energy of the elements at q: EA u_l^2 / (2 L0) + the bending
    energy (EI / L0)(2 t1^2 + 2 t1 t2 + 2 t2^2)."""
    _, _, fl = internal_forces(beam, np.asarray(q, float), tangent=False)
    L0 = beam.L0
    EA, EI = beam.E * beam.A, beam.E * beam.I
    N, M1, M2 = fl.T
    ul = N * L0 / EA
    # [t1, t2] = L0/(6 EI) [[2, -1], [-1, 2]] [M1, M2]
    t1 = L0 / (6 * EI) * (2 * M1 - M2)
    t2 = L0 / (6 * EI) * (-M1 + 2 * M2)
    return float(np.sum(0.5 * EA * ul ** 2 / L0 + 0.5 * (M1 * t1 + M2 * t2)))
