"""analysis.gas_in_liquid (the falling patch's "gas in the liquid bulk" at
the end of a run): a gas particle whose every neighbour within 2 h is liquid,
away from the walls — also on the last snapshot of a run that failed
unstable, whose non-finite particles are left out (that snapshot made the
sweep's index build stop with a k-d tree error, so no index.csv was written)."""
import numpy as np

from sphimpact.workflow.analysis import gas_in_liquid


def _block():
    """A liquid lattice (phase 1) with one gas particle (phase 0) inside it,
    one at its edge next to gas, and one near the wall y = 0."""
    g = np.arange(12) * 0.1
    x, y = (a.ravel() for a in np.meshgrid(g, g + 0.05, indexing="ij"))
    phase = np.ones(x.size, np.int64)
    inside = np.argmin(np.hypot(x - 0.6, y - 0.65))
    edge = np.argmin(np.hypot(x - 1.1, y - 0.65))
    wall = np.argmin(np.hypot(x - 0.6, y - 0.05))
    edge_gas = np.argmin(np.hypot(x - 1.1, y - 0.75))
    phase[[inside, edge, wall, edge_gas]] = 0
    return x, y, phase, np.full(x.size, 0.15), inside


def test_gas_in_the_bulk_found_walls_and_gas_neighbours_excluded():
    x, y, phase, h, inside = _block()
    assert list(gas_in_liquid(x, y, phase, h, 0, walls=((1, 0.0),))) == [inside]


def test_non_finite_particles_are_left_out():
    x, y, phase, h, inside = _block()
    x, y, h = x.copy(), y.copy(), h.copy()
    far = np.argmin(np.hypot(x - 0.1, y - 1.15))
    x[far] = np.nan                                   # a blown-up particle
    h[far] = np.nan
    phase[far] = 0
    y[0] = np.inf
    assert list(gas_in_liquid(x, y, phase, h, 0, walls=((1, 0.0),))) == [inside]
