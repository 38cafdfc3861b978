"""Results must not depend on what was compiled before (sphimpact/jit.py).

The defect this guards against: the specialised flux loops and steppers are
made by factories (closures over option constants). numba names a compiled
function after its qualified name and a per-process counter, so two variants
of one factory compiled in different processes could get the same symbol;
loaded from the on-disk cache and linked into one stepper, one replaced the
other. Reproduced on the old code with an empty cache: the R1 gas column,
then a water/water shock tube, then the README's water/air shock tube failed
("particle outside the domain"), which succeeds with a fresh cache. Every
variant now compiles under a name of its own (jit.variant).

The test: one fresh cache directory, filled by separate processes in that
order (the reproduction), then read by separate processes in two other
orders. Every run must equal, bit for bit, the same run computed in this
test process (whose kernels come from the package's own cache, compiled in
yet another order): the code is deterministic (serial 1D pair loops, no
threads below 50,000 pairs), so any difference is a cache-history effect.
"""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
from sphimpact.jit import variant

# (label, scene, overrides): three effect sets that share flux-loop variants
RUNS = {
    "R1": (None, ["numerics.t_end=0.05"]),                         # gravity, walls, interface
    "water_water": ("shock_tube_1d", ["right.phase=water"]),       # walls, one phase
    "water_air": ("shock_tube_1d", []),                             # walls, interface, no gravity
}
ORDERS = (("R1", "water_water", "water_air"),     # fills the cache (the reproduction)
          ("water_air", "R1", "water_water"),
          ("water_water", "water_air", "R1"))

SCRIPT = """
import sys, numpy as np
from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
name, overrides, out = sys.argv[1], sys.argv[2:-1], sys.argv[-1]
r = simulate(load_scene(None if name == "-" else name, overrides))
np.savez(out, probe=r.probe_pressure, x=r.snapshots["x"], u=r.snapshots["u"],
         rho=r.snapshots["rho"], n_steps=r.n_steps)
"""


def _fields(result):
    return {"probe": result.probe_pressure, "x": result.snapshots["x"],
            "u": result.snapshots["u"], "rho": result.snapshots["rho"],
            "n_steps": result.n_steps}


@pytest.fixture(scope="module")
def in_process():
    return {k: _fields(simulate(load_scene(s, ov))) for k, (s, ov) in RUNS.items()}


def test_runs_equal_whatever_was_compiled_before(in_process, clean_env, tmp_path):
    env = dict(clean_env, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"), NUMBA_NUM_THREADS="1")
    for k, order in enumerate(ORDERS):
        for label in order:
            scene, overrides = RUNS[label]
            out = tmp_path / f"{k}_{label}.npz"
            res = subprocess.run([sys.executable, "-c", SCRIPT, scene or "-", *overrides,
                                  str(out)], env=env, cwd=tmp_path, capture_output=True,
                                 text=True, timeout=900)
            assert res.returncode == 0, f"order {order}, {label}: {res.stderr[-2000:]}"
            got = np.load(out)
            for name, ref in in_process[label].items():
                assert np.array_equal(got[name], ref), (order, label, name)
    cached = list((tmp_path / "numba-cache").rglob("*.nbi"))
    assert len(cached) > 10          # the runs did go through that cache


def test_variant_names_are_checked():
    """jit.variant refuses a closure over anything but constants (a dispatcher
    in the closure would change the cache key in every process) and a second
    variant under a taken name with other constants."""
    def factory(k, obj=None):
        def f(x):
            return x + k if obj is None else obj(x)
        return f
    variant(factory(1), "test_variant_add1")
    variant(factory(1), "test_variant_add1")          # the same constants: fine
    with pytest.raises(ValueError, match="already names"):
        variant(factory(2), "test_variant_add1")
    with pytest.raises(TypeError, match="plain constants"):
        variant(factory(0, obj=np.abs), "test_variant_obj")


def test_digest_covers_every_module_with_compiled_code():
    """The cache is cleared when a compiled layer changes (jit.sources_digest):
    every module that compiles code, or that compiled code reads constants
    from (engine/, physics/, parallel/), is hashed; the CLI, scene, workflow
    and report layers are not (editing them keeps the cache)."""
    from pathlib import Path

    import sphimpact
    from sphimpact.jit import compiled_sources
    pkg = Path(sphimpact.__file__).parent
    hashed = {p.relative_to(pkg).as_posix() for p in compiled_sources()}
    for path in pkg.rglob("*.py"):
        rel = path.relative_to(pkg).as_posix()
        text = path.read_text()
        if "@njit" in text or "variant(" in text or "import njit" in text:
            assert rel in hashed, rel
    assert {"engine/stepper.py", "physics/fluxes.py", "physics/effects.py", "jit.py"} <= hashed
    assert not hashed & {"cli.py", "config/scene.py", "report/builder.py", "io/vtk.py"}


def test_every_cache_directory_is_purged_against_its_own_stamp(tmp_path):
    """jit.purge_if_stale: a cache directory's kernels survive only under the
    digest it was stamped with. The defect this guards against: one stamp for
    every directory, so that a process under NUMBA_CACHE_DIR=A stamped the
    new sources and a later process under B loaded B's stale kernels."""
    from sphimpact.jit import purge_if_stale

    def fill(cache):
        (cache / "engine").mkdir(parents=True, exist_ok=True)
        for name in ("stepper-1.py311.nbi", "stepper-1.py311.1.nbc"):
            (cache / "engine" / name).write_bytes(b"kernel")
        return sorted(cache.rglob("*.nb*"))

    a, b = tmp_path / "A", tmp_path / "B"
    fill(a), fill(b)
    assert purge_if_stale(a, "old") and not list(a.rglob("*.nb*"))   # never stamped
    assert purge_if_stale(b, "old")
    fill(a), fill(b)                                                 # compiled from "old"
    assert not purge_if_stale(a, "old") and len(list(a.rglob("*.nb*"))) == 2
    # the sources change; a process under A sees it first
    assert purge_if_stale(a, "new") and not list(a.rglob("*.nb*"))
    # B's kernels are still those of "old": B is purged in its turn, once
    assert purge_if_stale(b, "new") and not list(b.rglob("*.nb*"))
    fill(b)
    assert not purge_if_stale(b, "new") and len(list(b.rglob("*.nb*"))) == 2

