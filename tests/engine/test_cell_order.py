"""Particles stored in cell order (engine/neighbours.py cell_order, the
stepper's re-sort at Verlet rebuilds) and the threaded per-pair passes
(engine/threads.py): the storage order and the thread count change only the
summation order, never which particle is which in the output."""
import dataclasses

import numba
import numpy as np
import pytest

from sphimpact.config.scene import Scene, load_scene
from sphimpact.engine.driver import simulate
from sphimpact.engine.neighbours import (build_neighbour_list, cell_order,
                                         fluid_pair_geometry)
from sphimpact.engine.state import dim_tag
from sphimpact.engine.threads import build_neighbour_list_threaded, geometry_threaded

COARSE = ["numerics.dx=0.25", "numerics.t_end=0.05", "output.snapshot_every=0.025"]


def test_cell_order_is_a_stable_sort_by_cell():
    rng = np.random.default_rng(0)
    x = rng.uniform(0.0, 3.0, (2, 500))
    w = 0.4
    perm = cell_order(x, w)
    assert np.array_equal(np.sort(perm), np.arange(500))
    # the key of the candidate search: cells of width w, axis 0 fastest
    lo = x.min(axis=1)
    c = np.floor((x - lo[:, None]) / w).astype(int)
    key = c[0] + (c[0].max() + 1) * c[1]
    assert np.all(np.diff(key[perm]) >= 0)
    # stable: within a cell, increasing particle index
    same = np.diff(key[perm]) == 0
    assert np.all(np.diff(perm)[same] > 0)
    # an already sorted 1D lattice stays as it is (so 1D runs are unchanged)
    x1 = np.linspace(0.0, 1.0, 101)[None, :]
    assert np.array_equal(cell_order(x1, 0.05), np.arange(101))


def test_shuffled_storage_gives_the_same_run_in_the_initial_order():
    """A run whose particles start in a random order (what the storage order
    becomes once a flow mixes them) equals the run from the lattice order,
    particle by particle in the output, to round-off: the stepper re-sorts
    them and the snapshots put every particle back at its initial index."""
    scene = load_scene("falling_patch_2d", COARSE)
    ref = simulate(scene)
    setup = scene.case.build(scene)
    perm = np.random.default_rng(7).permutation(setup.y.shape[1])

    class ShuffledCase(type(scene.case)):
        def build(self, sc):
            return dataclasses.replace(setup, y=np.ascontiguousarray(setup.y[:, perm]),
                                       phase=np.ascontiguousarray(setup.phase[perm]))

    class ShuffledScene(Scene):
        @property
        def case(self):
            return ShuffledCase()

    shuffled = ShuffledScene(scene.data, source=scene.source)
    run = simulate(shuffled)
    assert run.n_steps == ref.n_steps
    for name in ("x", "y", "u", "v", "p", "rho", "phase"):
        a = run.snapshots[name]              # particle k of the shuffled start ...
        b = ref.snapshots[name][:, perm]     # ... is particle perm[k] of the lattice start
        # the same sums in another order over ~1,000 steps: round-off growth,
        # relative to the field's scale (observed ~1e-12)
        scale = np.abs(b).max()
        if name in ("u", "v"):      # round-off of p through the impedance (see below)
            scale = np.abs(ref.snapshots["p"]).max() / (1.2 * 343.0)
        assert np.all(np.abs(a - b) <= 1e-9 * scale), name
    assert np.allclose(run.probe_pressure, ref.probe_pressure, rtol=1e-9, atol=1e-9 * 1e5)


def test_threaded_geometry_is_the_serial_pass_bit_for_bit():
    rng = np.random.default_rng(2)
    n = 6000
    x = rng.uniform(0.0, 8.0, (2, n))
    h = np.full(n, 0.12) * rng.uniform(0.9, 1.1, n)
    phase = np.zeros(n, np.int64)
    nl = build_neighbour_list(x, h, phase, np.zeros(0, np.int64), np.zeros((0, 3), np.int64),
                              np.zeros((2, 0)), 0.05, 0, 1)
    c0, c1 = nl.bounds[0], nl.bounds[1]
    assert c1 - c0 > 50_000                 # long enough to split
    outs = []
    for nt in (1, 2, 3):
        arrs = (np.zeros(c1, np.int64), np.zeros(c1, np.int64), np.zeros(c1),
                np.zeros((2, c1)), np.zeros(c1))
        if nt == 1:
            k = fluid_pair_geometry(nl.cand, c0, c1, x, h, *arrs[:3], arrs[3], arrs[4], 0,
                                    dim_tag(2))
        else:
            k = geometry_threaded(nt, nl.cand, c0, c1, x, h, *arrs[:3], arrs[3], arrs[4], 0,
                                  dim_tag(2))
        outs.append((k, arrs))
    k1, ref = outs[0]
    assert 0 < k1 < c1                      # some candidates are outside the support
    for k, arrs in outs[1:]:
        assert k == k1
        for a, b in zip(arrs, ref):
            assert np.array_equal(a[..., :k1], b[..., :k1])


def test_threaded_build_is_the_serial_list_bit_for_bit():
    """The candidate scan on chunks of the cell-sorted points joined in chunk
    order: the same candidates in the same order and classes as the serial
    build (two phases and wall ghosts, so every class is present), with a
    capacity hint large enough and one far too small (the chunks run out and the
    scan is repeated with longer rows)."""
    rng = np.random.default_rng(5)
    n, ng = 5000, 600
    x = rng.uniform(0.0, 7.0, (2, n))
    h = np.full(n, 0.12) * rng.uniform(0.9, 1.1, n)
    phase = rng.integers(0, 2, n).astype(np.int64)   # mixed phases: every class
    gsrc = rng.choice(n, ng, replace=False).astype(np.int64)
    gwall = np.zeros((ng, 3), np.int64)
    xg = x[:, gsrc].copy()
    xg[1] = -xg[1]                           # mirrored below the wall y = 0
    ref = build_neighbour_list(x, h, phase, gsrc, gwall, xg, 0.05, 0, 3)
    assert all(ref.bounds[c + 1] > ref.bounds[c] for c in range(4))   # every class
    for nt in (2, 3):
        for cap in (0, 100):
            nl = build_neighbour_list_threaded(nt, x, h, phase, gsrc, gwall, xg, 0.05, cap, 3)
            assert np.array_equal(nl.cand, ref.cand) and np.array_equal(nl.bounds, ref.bounds)
            assert nl.builds[0] == 3 and nl.skin[0] == 0.05


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
def test_two_thread_run_equals_one_thread_run():
    """The whole stepping loop (threaded geometry, kernel sums, shifting, MUSCL
    sums, pair vectors, fluxes and primitives) on 2 threads against 1 thread,
    the default R1 at dx 0.1 m (above the pair and particle counts where
    threads are used), a few steps."""
    scene = load_scene("falling_patch_2d", ["numerics.t_end=0.004",
                                            "output.snapshot_every=0.004"])
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = simulate(scene)
        numba.set_num_threads(2)
        two = simulate(scene)
    finally:
        numba.set_num_threads(before)
    assert one.extra_attrs["n_pairs"] > 50_000
    # each run records what set its summation order (a repeat is bitwise only at the same)
    assert (one.extra_attrs["threads"], two.extra_attrs["threads"]) == (1, 2)
    assert one.extra_attrs["mpi_ranks"] == two.extra_attrs["mpi_ranks"] == 1
    p_max = np.abs(one.snapshots["p"][-1]).max()
    # summation order only, over a few steps: round-off of the fields' scale.
    # The gas at rest moves only by pressure differences of ~100 Pa on 1e5 Pa:
    # the velocity's round-off scale is that of the pressure through the
    # acoustic impedance, p / (rho c) of the gas (1.2 kg/m^3, 343 m/s), not |u|
    # (observed: 4e-7 Pa, 1e-11 m/s, 7e-15 m).
    scale = {"x": 10.0, "y": 15.0, "u": p_max / (1.2 * 343.0), "v": p_max / (1.2 * 343.0),
             "p": p_max}
    for name in ("x", "y", "u", "v", "p"):
        a, b = two.snapshots[name][-1], one.snapshots[name][-1]
        assert np.all(np.abs(a - b) <= 1e-11 * scale[name]), name
    # the kernel sums (threaded over the same-phase pairs): the filling ratio of
    # every step to round-off (sums of ~30 terms ~1 in another order), the same
    # void flags
    ok = np.isfinite(one.filling_min)
    assert ok.sum() > 3 and np.array_equal(ok, np.isfinite(two.filling_min))
    assert np.all(np.abs(two.filling_min[ok] - one.filling_min[ok]) <= 1e-13)
    assert np.array_equal(two.void_particles[ok], one.void_particles[ok])
