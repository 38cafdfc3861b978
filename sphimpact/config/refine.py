"""Refinement zones: a graded initial particle distribution (docs/METHOD.md §2.8).

A scene of a kind that builds its particles on one lattice (``Case.refinable``)
may give boxes in which the lattice is finer:

    [refine]
    dx   = [0.05]          # m, the spacing in each box: numerics.dx / an integer
    x_lo = [0.0]           # m, one entry per box (columns of a table, as
    x_hi = [6.0]           #    wall_motion.times): box i is
    y_lo = [0.0]           #    [x_lo[i], x_hi[i]] x [y_lo[i], y_hi[i]]
    y_hi = [2.0]
    packing = true         # (default) relax the particles at the jumps
    background_pressure = 0.0   # Pa (default 0): p_b of the momentum fluxes

Every cell of the coarse lattice (spacing numerics.dx) whose centre lies in a
box is split into k^d cells of spacing dx/k, k = numerics.dx / refine.dx
(the finest box wins where boxes overlap). The cells tile the region exactly,
so the particle volumes sum to its measure and the phase boundaries of the
coarse lattice stay where they were; the smoothing length follows each
particle's volume (h = eta omega^(1/d), engine/state.py). Nest boxes to keep
each jump at a ratio of 2 (the resolution-jump tests use 2). At a jump a
uniform pressure pushes the particles (the pair terms' kernel-gradient sum
does not vanish there); ``packing`` moves the particles near the jumps until
it (nearly) does (cases/setup.relax_jumps). ``background_pressure`` p_b makes
the momentum fluxes carry p - p_b (antisymmetric: conservation unchanged),
so that a fluid at rest at p_b is exactly at rest across any jump; where
p < p_b the pair terms pull instead (tensile instability, METHOD §2.8).

This module is light (standard library only): the scene checks and the
particle count (config/estimate.py) run before numpy is imported;
``cases/setup.graded_lattice`` builds the particles from the same cell ranges.
"""
from __future__ import annotations

import math

from sphimpact.config.specs import Bool, Num, NumList, err

AXES = "xyz"
#: [refine] keys with a default (the others are required in a [refine] table)
OPTIONAL = ("refine.packing", "refine.background_pressure")
#: relative tolerance of "numerics.dx is an integer multiple of refine.dx"
_RATIO_TOL = 1e-9


def refine_keys(dim: int) -> dict:
    """The [refine] keys of a d-dimensional refinable kind and their specs."""
    keys = {"refine.dx": NumList("m")}
    for a in AXES[:dim]:
        keys[f"refine.{a}_lo"] = NumList("m")
        keys[f"refine.{a}_hi"] = NumList("m")
    keys["refine.packing"] = Bool()
    keys["refine.background_pressure"] = Num("Pa", lambda v: v >= 0,
                                             "must be a pressure >= 0 Pa (0: absolute pressures "
                                             "in the momentum fluxes)")
    return keys


def check_refine(data: dict, dim: int, kind: str) -> None:
    """Cross-checks of a resolved [refine] table (raise InputError naming the key)."""
    ref = data.get("refine")
    if not ref:
        return
    names = [f for f in refine_keys(dim) if f not in OPTIONAL]
    for f in names:
        if f.split(".", 1)[1] not in ref:
            raise err(f, f"missing: a [refine] table needs {', '.join(names)} (one entry per box)")
    n = len(ref["dx"])
    if n == 0:
        raise err("refine.dx", "is empty: give one spacing per box, or remove the [refine] table")
    for f in names[1:]:
        if len(ref[f.split(".", 1)[1]]) != n:
            raise err(f, f"has {len(ref[f.split('.', 1)[1]])} entries, refine.dx has {n}: "
                         "give one entry per box")
    dx = data["numerics"]["dx"]
    for i, dxb in enumerate(ref["dx"]):
        k = dx / dxb if dxb > 0 else 0.0
        if not (dxb > 0 and k >= 2 - _RATIO_TOL and abs(k - round(k)) <= _RATIO_TOL * k):
            raise err(f"refine.dx[{i}]", f"must be numerics.dx / an integer >= 2 (numerics.dx = "
                                         f"{dx!r} m; e.g. {dx / 2!r}), got {dxb!r}")
        for a in AXES[:dim]:
            lo, hi = ref[f"{a}_lo"][i], ref[f"{a}_hi"][i]
            if not lo < hi:
                raise err(f"refine.{a}_hi[{i}]", f"must be greater than refine.{a}_lo[{i}] = "
                                                 f"{lo!r} m (got {hi!r})")


def boxes(data: dict, dim: int) -> list[tuple[tuple, tuple, int]]:
    """The boxes of a resolved scene: (lo, hi, k) with k the split factor; []
    without a [refine] table."""
    ref = data.get("refine")
    if not ref:
        return []
    dx = data["numerics"]["dx"]
    return [(tuple(ref[f"{a}_lo"][i] for a in AXES[:dim]),
             tuple(ref[f"{a}_hi"][i] for a in AXES[:dim]),
             int(round(dx / ref["dx"][i]))) for i in range(len(ref["dx"]))]


def packing(data: dict) -> bool:
    """Whether the builder packs the particles at the jumps (refine.packing,
    default true: cases/setup.relax_jumps)."""
    return bool(data.get("refine", {}).get("packing", True))


def background_pressure(data: dict) -> float:
    """p_b of the momentum fluxes (refine.background_pressure, default 0)."""
    return float(data.get("refine", {}).get("background_pressure", 0.0))


def finest_spacing(data: dict) -> float:
    """The smallest initial particle spacing of a scene (numerics.dx without boxes)."""
    return min([data["numerics"]["dx"]] + list(data.get("refine", {}).get("dx", [])))


def cell_range(lo: float, dx: float, n: int, blo: float, bhi: float) -> tuple[int, int]:
    """Coarse cells [i0, i1) along one axis (centres lo + (i + 1/2) dx, n cells)
    whose centre lies in [blo, bhi)."""
    eps = 1e-9
    i0 = math.ceil((blo - lo) / dx - 0.5 - eps)
    i1 = math.ceil((bhi - lo) / dx - 0.5 - eps)
    return max(0, min(n, i0)), max(0, min(n, i1))


def split_factors(lo, dx: float, shape, bxs) -> dict:
    """{coarse cell index tuple: k} for the cells of a lattice (origin lo, shape
    cells per axis) that a box splits (the largest k where boxes overlap)."""
    out: dict = {}
    for blo, bhi, k in bxs:
        ranges = [cell_range(lo[a], dx, shape[a], blo[a], bhi[a]) for a in range(len(shape))]
        cells = [()]
        for i0, i1 in ranges:
            cells = [c + (i,) for c in cells for i in range(i0, i1)]
        for c in cells:
            if out.get(c, 1) < k:
                out[c] = k
    return out


def graded_count(lo, hi, dx: float, bxs) -> int:
    """Particles of the graded lattice of the box [lo, hi] (cases/setup.graded_lattice)."""
    shape = [int(round((h - l) / dx)) for l, h in zip(lo, hi)]
    d = len(shape)
    n = math.prod(shape)
    return n + sum(k ** d - 1 for k in split_factors(lo, dx, shape, bxs).values())
