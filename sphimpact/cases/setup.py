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

__all__ = ["Probe", "Setup", "resolved_phases", "builder_inputs", "pack_state", "densities",
           "lattice", "hydrostatic_pressure", "phase_table"]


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
    return (scene.data["geometry"], scene.data["numerics"]["dx"], scene.data["scene"]["gravity"],
            phases, phase_table(phases))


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
    nx = int(round((hi[0] - lo[0]) / dx))
    ny = int(round((hi[1] - lo[1]) / dx))
    gx = lo[0] + (np.arange(nx) + 0.5) * dx
    gy = lo[1] + (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(gx, gy, indexing="ij")
    return np.vstack((X.ravel(), Y.ravel()))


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
