"""Initial particle sets of the built-in scene kinds (PHYSICS.md §5).

A setup is everything the engine needs to start: the packed state, phase
ids, the phase EOS table, walls and probes, plus the scene's reference
pressure p0 and impact number. One builder per scene kind.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .eos import PREF, eos_density, phase_table
from .errors import InputError


@dataclass
class Probe:
    name: str
    point: np.ndarray        # (d,) wall point
    normal: np.ndarray       # (d,) inward normal


@dataclass
class Setup:
    y: np.ndarray            # packed state (x, omega, m, q): (2d + 2, n)
    phase: np.ndarray        # (n,) int64
    eos: np.ndarray          # (n_phase, 5) phase table, see eos.py
    phase_names: list
    walls: np.ndarray        # (n_wall, 3, d): point, inward normal, velocity
    probes: list
    domain_lo: np.ndarray    # (d,) no particle may leave [lo, hi]
    domain_hi: np.ndarray
    p0: float
    impact_number: float
    extra: dict = field(default_factory=dict)
    # interface probes: the lowest particle of a phase in the vertical column
    # through a point (diagnostics.record): name, horizontal point, phase id
    interface_probes: list = field(default_factory=list)

    @property
    def dim(self) -> int:
        return (self.y.shape[0] - 2) // 2


def resolved_phases(scene) -> list[dict]:
    """Phase dicts in phase-id order with p_ref filled: K for a perfect gas;
    for a Tait liquid the given p_ref, else the p0 of the first gas phase."""
    data = scene.data["phases"]
    names = list(scene.phases)
    gas_p0 = None
    for name in names:
        ph = data[name]
        if ph["eos"] == "perfect_gas":
            gas_p0 = ph["rho0"] * ph["c0"] ** 2 / ph["gamma"]
            break
    out = []
    for name in names:
        ph = dict(data[name])
        if ph["eos"] == "perfect_gas":
            ph["p_ref"] = ph["rho0"] * ph["c0"] ** 2 / ph["gamma"]
        elif ph.get("p_ref") is None:
            ph["p_ref"] = gas_p0 if gas_p0 is not None else 101325.0
        out.append(ph)
    return out


def _pack(x, omega, mass, vel):
    d = x.shape[0]
    n = x.shape[1]
    y = np.empty((2 * d + 2, n))
    y[:d] = x
    y[d] = omega
    y[d + 1] = mass
    y[d + 2:] = mass * vel
    return y


def _density(table, k, p):
    rho0, c0, gam, pref, _ = table[k]
    return np.array([eos_density(pp, rho0, c0, gam, pref) for pp in np.atleast_1d(p)])


def gas_column_1d(scene) -> Setup:
    """Closed vertical tube: gas / liquid / gas from the bottom (x = 0 up)."""
    g = scene.data["geometry"]
    num = scene.data["numerics"]
    dx = num["dx"]
    grav = scene.data["scene"]["gravity"]
    phases = resolved_phases(scene)
    table = phase_table(phases)
    ig, il = scene.phases.index("gas"), scene.phases.index("liquid")
    segs = [(g["gas_below"], ig), (g["liquid"], il), (g["gas_above"], ig)]
    xs, ph = [], []
    z0 = 0.0
    for length, k in segs:
        n = int(round(length / dx))
        if abs(n * dx - length) > 1e-9 * length:
            raise InputError("numerics.dx", f"must divide every segment length "
                             f"(geometry segment {length} m is not a multiple of {dx} m)")
        xs.append(z0 + (np.arange(n) + 0.5) * dx)
        ph.append(np.full(n, k))
        z0 += length
    x = np.concatenate(xs)[None, :]
    phase = np.concatenate(ph).astype(np.int64)
    top = z0
    p0 = table[ig, 3]  # gas p0 = K
    if scene.data["scene"]["init"] == "hydrostatic" and grav > 0:
        p = _hydrostatic_pressure(x[0], phase, table, grav, top, p0)
    else:
        p = np.full(x.shape[1], p0)
    rho = np.empty_like(p)
    for k in range(len(phases)):
        sel = phase == k
        rho[sel] = _density(table, k, p[sel])
    omega = np.full(x.shape[1], dx)
    walls = np.array([[[0.0], [1.0], [0.0]], [[top], [-1.0], [0.0]]])
    probes = [Probe("bottom", np.array([0.0]), np.array([1.0])),
              Probe("top", np.array([top]), np.array([-1.0]))]
    rho_l = phases[il]["rho0"]
    impact = rho_l * grav * g["liquid"] / p0 if grav > 0 else float("nan")
    return Setup(_pack(x, omega, rho * omega, np.zeros_like(x)), phase, table,
                 list(scene.phases), walls, probes, np.array([0.0]), np.array([top]),
                 p0, impact)


def _hydrostatic_pressure(z, phase, table, grav, top, p_top):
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
        rho0, c0, gam, pref, _ = table[k]
        sol = solve_ivp(lambda _z, pp: [-eos_density(pp[0], rho0, c0, gam, pref) * grav],
                        (z_cur, z_end), [p_cur], t_eval=None, dense_output=True,
                        rtol=1e-12, atol=1e-9)
        p[order[start:end]] = sol.sol(zs[start:end])[0]
        p_cur = float(sol.sol(z_end)[0])
        z_cur = z_end
        start = end
    return p


def shock_tube_1d(scene) -> Setup:
    """Two constant states, each its own phase, meeting at geometry.interface."""
    g = scene.data["geometry"]
    dx = scene.data["numerics"]["dx"]
    phases = resolved_phases(scene)
    table = phase_table(phases)
    n = int(round(g["length"] / dx))
    x = (np.arange(n) + 0.5) * dx
    left = x < g["interface"]
    phase = np.empty(n, np.int64)
    p = np.empty(n)
    u = np.empty(n)
    for side, sel in (("left", left), ("right", ~left)):
        st = scene.data[side]
        phase[sel] = scene.phases.index(st["phase"])
        p[sel] = st["p"]
        u[sel] = st["u"]
    rho = np.empty(n)
    for k in range(len(phases)):
        sel = phase == k
        if sel.any():
            rho[sel] = _density(table, k, p[sel])
    omega = np.full(n, dx)
    length = g["length"]
    walls = (np.array([[[0.0], [1.0], [0.0]], [[length], [-1.0], [0.0]]])
             if g["walls"] else np.zeros((0, 3, 1)))
    probes = [Probe("left_wall", np.array([0.0]), np.array([1.0])),
              Probe("right_wall", np.array([length]), np.array([-1.0]))]
    gas = [k for k, ph in enumerate(phases) if ph["eos"] == "perfect_gas"]
    p0 = float(table[gas[0], 3]) if gas else float(scene.data["right"]["p"])
    return Setup(_pack(x[None, :], omega, rho * omega, u[None, :]), phase, table,
                 list(scene.phases), walls, probes,
                 # an open tube (no walls) may expand freely
                 np.array([0.0 if g["walls"] else -np.inf]),
                 np.array([length if g["walls"] else np.inf]),
                 p0, float("nan"))


def _lattice(lo, hi, dx):
    """Cell centres of a rectangle [lo, hi] (2 components) on a dx lattice."""
    nx = int(round((hi[0] - lo[0]) / dx))
    ny = int(round((hi[1] - lo[1]) / dx))
    gx = lo[0] + (np.arange(nx) + 0.5) * dx
    gy = lo[1] + (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(gx, gy, indexing="ij")
    return np.vstack((X.ravel(), Y.ravel()))


def falling_patch_2d(scene) -> Setup:
    """Closed tank full of gas with a liquid rectangle above the floor
    (PHYSICS.md §5, Table 2). x horizontal, centre line x = 0; y up.
    symmetry: the half tank x >= 0, with a symmetry plane (slip wall) at x = 0."""
    g = scene.data["geometry"]
    dx = scene.data["numerics"]["dx"]
    grav = scene.data["scene"]["gravity"]
    phases = resolved_phases(scene)
    table = phase_table(phases)
    ig, il = scene.phases.index("gas"), scene.phases.index("liquid")
    W, H = g["tank_width"], g["tank_height"]
    w, hp, z0 = g["patch_width"], g["patch_height"], g["drop_height"]
    x_lo = 0.0 if g["symmetry"] else -0.5 * W
    x = _lattice((x_lo, 0.0), (0.5 * W, H), dx)
    inside = (np.abs(x[0]) < 0.5 * w) & (x[1] > z0) & (x[1] < z0 + hp)
    phase = np.where(inside, il, ig).astype(np.int64)
    p0 = table[ig, PREF]    # gas p0 = K
    rho = np.where(inside, _density(table, il, [p0])[0],
                   _density(table, ig, [p0])[0])
    omega = np.full(x.shape[1], dx * dx)
    e0, e1 = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    zero = np.zeros(2)
    walls = np.array([[[x_lo, 0.0], e0, zero],          # centre plane (symmetry) or left wall
                      [[0.5 * W, 0.0], -e0, zero],      # right wall
                      [[0.0, 0.0], e1, zero],           # floor
                      [[0.0, H], -e1, zero]])           # roof
    probes = [Probe("bottom_centre", np.array([0.0, 0.0]), e1),
              Probe("bottom_patch_edge", np.array([0.5 * w, 0.0]), e1)]
    rho_l = phases[il]["rho0"]
    impact = rho_l * grav * hp / p0 if grav > 0 else float("nan")
    return Setup(_pack(x, omega, rho * omega, np.zeros_like(x)), phase, table,
                 list(scene.phases), walls, probes, np.array([x_lo, 0.0]), np.array([0.5 * W, H]),
                 p0, impact,
                 interface_probes=[("centre_line", np.array([0.0]), il)])


BUILDERS = {"gas_column_1d": gas_column_1d, "shock_tube_1d": shock_tube_1d,
            "falling_patch_2d": falling_patch_2d}


def build(scene) -> Setup:
    return BUILDERS[scene.kind](scene)
