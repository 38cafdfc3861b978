"""Laplace problems on the cells of a square lattice (pure numpy/scipy): the
five-point finite-volume operator that the wave scene's initial pressure
(cases/setup.incompressible_pressure) and the pocket's effective mass
(wave_theory.added_mass) both solve."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Neighbour directions (di, dj): +x, -x, +y, -y.
DIRECTIONS = ((1, 0), (-1, 0), (0, 1), (0, -1))


@dataclass
class CellSystem:
    """The unknowns are the cells of ``inside`` (cells[k] = (i, j)). ``A``
    holds the fluxes between unknown neighbours and a Dirichlet condition,
    value 0, half a cell beyond every face towards a ``free`` cell (ghost
    -u_k: coefficient -2); ``faces[dir]`` tells, per unknown and direction,
    what lies there: 0 another unknown, 1 a free cell, 2 the grid's edge, 3
    any other cell (the caller's boundary, e.g. a pocket)."""
    cells: np.ndarray
    A: object
    faces: dict

    def field(self, values, shape):
        out = np.full(shape, np.nan)
        out[self.cells[:, 0], self.cells[:, 1]] = values
        return out


def five_point_system(inside, free) -> CellSystem:
    """The five-point operator on the cells of ``inside`` (nx, ny) bool with
    phi = 0 half a cell beyond the faces towards ``free`` cells; the grid's
    edges and other cells are zero-flux faces (their conditions go into the
    right-hand side, CellSystem.faces)."""
    from scipy.sparse import coo_matrix
    nx, ny = inside.shape
    idx = -np.ones((nx, ny), np.int64)
    cells = np.argwhere(inside)
    n = len(cells)
    idx[cells[:, 0], cells[:, 1]] = np.arange(n)
    k = np.arange(n)
    rows, cols, vals = [k], [k], []
    diag = np.zeros(n)
    faces = {}
    for di, dj in DIRECTIONS:
        ni, nj = cells[:, 0] + di, cells[:, 1] + dj
        grid = (ni >= 0) & (ni < nx) & (nj >= 0) & (nj < ny)
        nb = np.full(n, -1, np.int64)
        nb[grid] = idx[ni[grid], nj[grid]]
        kind = np.full(n, 2, np.int8)
        kind[grid] = 3
        kind[nb >= 0] = 0
        fr = np.zeros(n, bool)
        fr[grid] = free[ni[grid], nj[grid]]
        kind[fr & (nb < 0)] = 1
        own = kind == 0
        rows.append(k[own]), cols.append(nb[own]), vals.append(np.ones(own.sum()))
        diag[own] -= 1.0
        diag[kind == 1] -= 2.0
        faces[(di, dj)] = kind
    vals.insert(0, diag)
    A = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                   shape=(n, n)).tocsr()
    return CellSystem(cells, A, faces)
