"""What a case builds for the engine: the initial particles (:class:`Setup`)
and the helpers the builders share (phase tables, packing, lattices,
hydrostatic layers)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from sphimpact.engine.state import StateLayout
from sphimpact.physics.eos import C0, GAMMA, PREF, RHO0, eos_density, phase_table
from sphimpact.config.specs import rest_pressures
from sphimpact.physics.effects import key_value

__all__ = ["Probe", "Setup", "resolved_phases", "builder_inputs", "pack_state", "densities",
           "lattice", "graded_lattice", "scene_lattice", "relax_jumps", "hydrostatic_pressure", "phase_table"]


@dataclass
class Probe:
    name: str
    point: np.ndarray        # (d,) wall point
    normal: np.ndarray       # (d,) inward normal


@dataclass
class Setup:
    y: np.ndarray            # packed particle state (engine/state.py StateLayout): (n_rows, n)
    phase: np.ndarray        # (n,) int64
    eos: np.ndarray          # (n_phase, 5) phase table, see physics/eos.py
    phase_names: list
    walls: np.ndarray        # (n_wall, 3, d): point, inward normal, velocity
    probes: list
    domain_lo: np.ndarray    # (d,) no particle may leave [lo, hi]
    domain_hi: np.ndarray
    p0: float
    impact_number: float
    extra: dict = field(default_factory=dict)
    # interface probes: the lowest particle of a phase in the vertical column
    # through a point (engine/diagnostics.py): name, horizontal point, phase id
    interface_probes: list = field(default_factory=list)
    # names of the walls, one per row of ``walls`` (Case.wall_names)
    wall_names: list = field(default_factory=list)
    # False: the fluid does not fill the box (a free surface, docs/METHOD.md §3.8)
    fills_domain: bool = True
    # an elastic structure (physics/structure.py): {"beam": physics/beam.Beam,
    # "width": section width, "below": rigid section under its clamped root,
    # "marker": (node, zeta, eta) of the recorded point}; None: no structure
    structure: dict | None = None

    @property
    def domain_measure(self) -> float:
        """Length (1D), area (2D) or volume (3D) of the box [domain_lo, domain_hi]
        the particles fill (inf for an open domain, or one with a free surface:
        no volume balance): the void fraction is 1 - (sum of particle volumes)
        / this."""
        if not self.fills_domain:
            return float("inf")
        return float(np.prod(np.asarray(self.domain_hi) - np.asarray(self.domain_lo)))

    @property
    def dim(self) -> int:
        return StateLayout.from_rows(self.y.shape[0]).d


def resolved_phases(scene) -> list[dict]:
    """Phase dicts in phase-id order with p_ref filled (config/specs.rest_pressures)."""
    data = scene.data["phases"]
    names = list(scene.phases)
    pref = rest_pressures(data, names)
    return [dict(data[name], p_ref=pref[name]) for name in names]


def builder_inputs(scene):
    """What every builder starts from: (the [geometry] table, dx, gravity, the
    resolved phases, their EOS table)."""
    phases = resolved_phases(scene)
    approach = bool(key_value(scene, "numerics.wall_approach_upwind"))
    return (scene.data["geometry"], scene.data["numerics"]["dx"], scene.data["scene"]["gravity"],
            phases, phase_table(phases, wall_approach=approach))


def pack_state(x, omega, mass, vel):
    """The packed particle state from positions (d, n), volumes, masses and
    velocities (d, n): momentum = mass * velocity."""
    lay = StateLayout(x.shape[0])
    y = np.empty((lay.n_rows, x.shape[1]))
    y[lay.x] = x
    y[lay.omega] = omega
    y[lay.mass] = mass
    y[lay.momentum] = mass * vel
    return y


def densities(table, phase, p):
    """rho(p) per particle with the EOS of its phase (eos_density)."""
    rho = np.empty(len(phase))
    for k in range(table.shape[0]):
        sel = np.flatnonzero(phase == k)
        rho0, c0, gam, pref = (table[k, col] for col in (RHO0, C0, GAMMA, PREF))
        for i in sel:
            rho[i] = eos_density(p[i], rho0, c0, gam, pref)
    return rho


def lattice(lo, hi, dx):
    """Cell centres of a rectangle [lo, hi] (2 components) on a dx lattice."""
    return graded_lattice(lo, hi, dx, [])[0]


def graded_lattice(lo, hi, dx, boxes):
    """Cell centres and volumes of the box [lo, hi] (d components) on a dx
    lattice whose cells inside refinement boxes are split k^d times
    (config/refine.py: boxes = [(lo, hi, k)], cell_range decides which cells).
    Returns (x (d, n), omega (n,)): the coarse cells that are not split in
    lattice order (C order over the axes), then the split ones; the volumes
    sum to the box's measure (to round-off) and every split cell keeps its
    coarse cell's extent, so region boundaries on coarse cell faces stay
    exact. Without boxes: the plain lattice (as ``lattice`` in 2D)."""
    from sphimpact.config.refine import cell_range
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    d = len(lo)
    shape = tuple(int(round((hi[a] - lo[a]) / dx)) for a in range(d))
    k = np.ones(shape, dtype=np.int64)
    for blo, bhi, kb in boxes:
        sl = tuple(slice(*cell_range(lo[a], dx, shape[a], blo[a], bhi[a])) for a in range(d))
        k[sl] = np.maximum(k[sl], kb)
    idx = np.indices(shape).reshape(d, -1)          # C order, as np.meshgrid(indexing="ij")
    kf = k.ravel()
    xs, oms = [], []
    plain = kf == 1
    xs.append(lo[:, None] + (idx[:, plain] + 0.5) * dx)
    oms.append(np.full(int(plain.sum()), dx ** d))
    for kb in np.unique(kf[~plain]):
        sel = idx[:, kf == kb]                       # coarse cells split kb^d times
        sub = (np.indices((int(kb),) * d).reshape(d, -1) + 0.5) * (dx / kb)
        corner = lo[:, None] + sel * dx
        xs.append((corner[:, :, None] + sub[:, None, :]).reshape(d, -1))
        oms.append(np.full(xs[-1].shape[1], (dx / kb) ** d))
    return np.hstack(xs), np.concatenate(oms)


def scene_lattice(scene, lo, hi, table):
    """The particles of a refinable kind (Case.refinable): the lattice of
    [lo, hi] at numerics.dx, graded in the scene's [refine] boxes
    (graded_lattice) and packed at its jumps (relax_jumps, unless
    refine.packing = false); the momentum fluxes take the pressure relative
    to refine.background_pressure (column PBG of ``table``, set in place;
    docs/METHOD.md §2.8). Returns (x (d, n), omega (n,))."""
    from sphimpact.config.refine import background_pressure, boxes, packing
    from sphimpact.physics.eos import PBG
    num = scene.data["numerics"]
    bxs = boxes(scene.data, len(lo))
    x, omega = graded_lattice(lo, hi, num["dx"], bxs)
    table[:, PBG] = background_pressure(scene.data)
    if bxs:
        if packing(scene.data):
            x = relax_jumps(x, omega, num["eta"], lo, hi, num["renormalization"])[0]
    return x, omega


def relax_jumps(x, omega, eta, lo, hi, renormalised=True, tol=1e-6, max_iter=500,
                beta=0.3, layers=6.0, max_shift=0.25):
    """Positions of a graded lattice moved near its resolution jumps until a
    uniform pressure exerts no force on any particle (docs/METHOD.md §2.8).

    At a uniform pressure p the pair terms of the scheme push particle i with
    -2 p omega_i Gamma_i, Gamma_i = sum_j omega_j A_ij, A_ij the pair vector
    (physics/renormalisation.py: 1/2 (B_i + B_j) grad_i W_ij, or grad_i W_ij
    without renormalisation; h_ij the mean of the pair). On a uniform lattice
    Gamma vanishes by symmetry; at a jump of spacing it does not (at a 2:1
    jump in 1D, |h Gamma| = 0.14: a gas at rest at 1 bar starts moving at
    metres per second). The particles within ``layers`` kernel supports of
    a jump are moved down Gamma, x_i <- x_i - beta h_i^2 Gamma_i (the particle-
    shifting step, Lind et al. 2012, used as a packing iteration as in
    Colagrossi et al. 2012), until max |h_i Gamma_i| < tol, max_iter, or a
    particle would move more than ``max_shift`` of its spacing (beyond ~1/4
    the 2D square lattice wanders off instead of settling: the best iterate
    is kept);
    volumes, masses and every other particle stay as built. The faces of
    [lo, hi] are mirrors (the walls' ghost particles, physics/walls.py, do
    the same in the run). Returns (x, residual max |h Gamma| over the moved
    particles and their neighbours, largest displacement in units of the
    particle's spacing)."""
    from sphimpact.physics.kernels import SUPPORT, kernel_dwdr_pairs
    from sphimpact.physics.renormalisation import DET_MIN
    x = np.array(x, dtype=float)
    d, n = x.shape
    h = eta * omega ** (1.0 / d)
    reach = SUPPORT * float(h.max())
    spacing = omega ** (1.0 / d)

    # the volume classes (a graded lattice has one per spacing): class_pairs
    # queries each with its pairs' radius
    vol, cls = np.unique(omega, return_inverse=True)
    h_cls = eta * vol ** (1.0 / d)

    def pairs(x, who):
        """(i, source of j, x_j - x_i, grad factor f: grad_i W_ij = f (x_j - x_i))"""
        xa, sa = mirror_images(x, lo, hi, reach)
        i, k = class_pairs(x, who, xa, cls[sa], h_cls)
        dv = xa[:, k] - x[:, i]
        r = np.sqrt((dv ** 2).sum(0))
        j = sa[k]
        hij = 0.5 * (h[i] + h[j])
        ok = (r > 0.0) & (r < SUPPORT * hij)
        i, j, dv, r, hij = i[ok], j[ok], dv[:, ok], r[ok], hij[ok]
        return i, j, dv, kernel_dwdr_pairs(r, hij, d) / r

    # the particles near a jump: one of another volume within `layers` supports
    xa, sa = mirror_images(x, lo, hi, reach)
    mov = near_other_class(x, xa, cls[sa], cls, vol, h_cls, layers)
    if len(mov) == 0:
        return x, 0.0, 0.0
    # their neighbours (whose Gamma changes as they move), and theirs (B)
    ring = np.unique(np.concatenate([mov, pairs(x, mov)[1]]))
    ring2 = np.unique(np.concatenate([ring, pairs(x, ring)[1]]))
    x0 = x.copy()
    best, res = x.copy(), np.inf
    for _ in range(max_iter):
        i, j, dv, f = pairs(x, ring2 if renormalised else ring)
        if renormalised:
            mm = np.zeros((n, d, d))
            for a in range(d):
                for b in range(d):
                    mm[:, a, b] = np.bincount(i, omega[j] * f * dv[a] * dv[b], minlength=n)
            # inverted as physics/renormalisation.invert_moments: B = I where det M <= DET_MIN
            bm = np.broadcast_to(np.eye(d), (n, d, d)).copy()
            good = ring2[np.linalg.det(mm[ring2]) > DET_MIN]
            bm[good] = np.linalg.inv(mm[good])
            avec = 0.5 * np.einsum("kab,bk->ak", bm[i] + bm[j], dv * f)
        else:
            avec = dv * f
        g = np.zeros((d, n))
        for a in range(d):
            g[a] = np.bincount(i, omega[j] * avec[a], minlength=n)
        r_now = float(np.max(h[ring] * np.sqrt((g[:, ring] ** 2).sum(0))))
        shift = np.sqrt(((x - x0) ** 2).sum(0)) / spacing
        if shift.max() > max_shift:
            break                       # the packing wanders off the lattice: keep the best
        if r_now < res:
            best, res = x.copy(), r_now
        if r_now < tol:
            break
        x[:, mov] -= beta * h[mov] ** 2 * g[:, mov]
    x = best
    shift = float(np.max(np.sqrt(((x - x0) ** 2).sum(0)) / spacing))
    return x, res, shift


def mirror_images(x, lo, hi, reach):
    """The particles x (d, n) and their mirror images through every face of
    [lo, hi] within ``reach``, and through every combination of such faces
    (corner and edge images, as physics/walls.py): (positions, source index)."""
    import itertools
    d, n = x.shape
    xs, src = [x], [np.arange(n)]
    for faces in itertools.product(*[(None, lo[a], hi[a]) for a in range(d)]):
        if all(f is None for f in faces):
            continue
        near = np.ones(n, bool)
        for a, f in enumerate(faces):
            if f is not None:
                near &= np.abs(x[a] - f) < reach
        sel = np.flatnonzero(near)
        xi = x[:, sel].copy()
        for a, f in enumerate(faces):
            if f is not None:
                xi[a] = 2.0 * f - xi[a]
        xs.append(xi)
        src.append(sel)
    return np.hstack(xs), np.concatenate(src)


def class_pairs(x, who, xa, ca, h_cls, supports=1.0):
    """Candidate pairs (i, k) of the particles ``who`` (ascending) of x with
    the points xa (images, of volume class ca; a particle's class is
    ca[:n]), every pair with |xa_k - x_i| <= supports * 2 h_ij (h_ij the mean
    of the two classes' h_cls) and some beyond by a margin of 1e-9 (the exact
    test is the caller's): ordered by i, then k, the order of one search over
    all points, so the sums over them do not depend on the class loop. Each
    class's tree is queried with its pair radius, not with the largest h's
    (at an 8:1 grading that gave a fine particle ~10^4 candidates and a
    78,765-particle lattice tens of GB)."""
    from scipy.spatial import cKDTree

    from sphimpact.physics.kernels import SUPPORT
    n = x.shape[1]
    cls = ca[:n]
    ii, kk = [], []
    for b in range(len(h_cls)):
        kb = np.flatnonzero(ca == b)
        if not len(kb):
            continue
        tree = cKDTree(xa[:, kb].T)
        for a in range(len(h_cls)):
            wa = who[cls[who] == a]
            if not len(wa):
                continue
            rad = supports * SUPPORT * 0.5 * (h_cls[a] + h_cls[b]) * (1.0 + 1e-9)
            q = tree.query_ball_point(x[:, wa].T, rad)
            ii.append(np.repeat(wa, [len(v) for v in q]))
            kk.append(kb[np.concatenate(q).astype(np.int64)])
    i = np.concatenate(ii) if ii else np.zeros(0, np.int64)
    k = np.concatenate(kk) if kk else np.zeros(0, np.int64)
    order = np.lexsort((k, i))
    return i[order], k[order]


def near_other_class(x, xa, ca, cls, vol, h_cls, layers):
    """The particles of x with a point of xa (images, classes ca) of another
    volume (relative difference > 1e-9) at 0 < r < layers * 2 h_ij: the
    nearest such point of each class, found by the class's tree."""
    from scipy.spatial import cKDTree

    from sphimpact.physics.kernels import SUPPORT
    n = x.shape[1]
    near = np.zeros(n, bool)
    for b in range(len(vol)):
        kb = np.flatnonzero(ca == b)
        if not len(kb):
            continue
        tree = cKDTree(xa[:, kb].T)
        for a in range(len(vol)):
            if abs(vol[b] / vol[a] - 1.0) <= 1e-9:
                continue
            wa = np.flatnonzero(cls == a)
            lim = layers * SUPPORT * (0.5 * (h_cls[a] + h_cls[b]))
            dist, q = tree.query(x[:, wa].T, k=1, distance_upper_bound=lim * (1.0 + 1e-9))
            hit = np.isfinite(dist)
            k = kb[q[hit]]
            r = np.sqrt(((xa[:, k] - x[:, wa[hit]]) ** 2).sum(0))
            near[wa[hit][(r > 0.0) & (r < lim)]] = True
    return np.flatnonzero(near)


def hydrostatic_pressure(z, phase, table, grav, top, p_top):
    """p(z) from dp/dz = -rho(p) g integrated down from p(top) = p_top, with the
    phase of each layer (phase changes between neighbouring particles)."""
    order = np.argsort(-z)
    zs = z[order]
    ks = phase[order]
    p = np.empty_like(z)
    z_cur, p_cur = top, p_top
    start = 0
    n = len(zs)
    while start < n:
        k = ks[start]
        end = start
        while end < n and ks[end] == k:
            end += 1
        # layer boundary: halfway to the next particle of another phase (or the floor)
        z_end = 0.5 * (zs[end - 1] + zs[end]) if end < n else 0.0
        rho0, c0, gam, pref = (table[k, col] for col in (RHO0, C0, GAMMA, PREF))
        sol = solve_ivp(lambda _z, pp: [-eos_density(pp[0], rho0, c0, gam, pref) * grav],
                        (z_cur, z_end), [p_cur], t_eval=None, dense_output=True,
                        rtol=1e-12, atol=1e-9)
        p[order[start:end]] = sol.sol(zs[start:end])[0]
        p_cur = float(sol.sol(z_end)[0])
        z_cur = z_end
        start = end
    return p


def incompressible_pressure(liquid, dx, rho, grav, p_surface):
    """The pressure of an incompressible liquid at rest or in parallel shear
    flow on a 2D lattice (docs/METHOD.md §8.6): Laplace's equation on the
    liquid cells ``liquid`` (nx, ny) bool, with p = p_surface on the free
    surface (half a cell beyond a liquid cell next to a gas cell), dp/dy =
    -rho g on the floor (the cells below row 0), dp/dn = 0 on the side walls.

    This is the pressure whose gradient makes the initial acceleration
    divergence-free, -grad p / rho + g with lap p = -rho grad u : grad u^T,
    which vanishes for u = (U(y), 0). Five-point stencil, solved directly
    (scipy.sparse). Returns p (nx, ny), NaN outside the liquid."""
    from scipy.sparse.linalg import spsolve

    from sphimpact.grid_laplace import five_point_system
    # every cell but the liquid is gas: a free surface (p - p_surface = 0 there)
    sys_ = five_point_system(liquid, ~liquid)
    # the free surface: ghost 2 p_s - p_i, i.e. -2 p_s on the right; the floor
    # (the grid's edge below row 0): the ghost is p_i + rho g dx
    b = (-2.0 * p_surface * sum((kind == 1).astype(float) for kind in sys_.faces.values())
         - rho * grav * dx * (sys_.faces[(0, -1)] == 2))
    return sys_.field(spsolve(sys_.A, b), liquid.shape)
