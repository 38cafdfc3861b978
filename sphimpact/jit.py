"""Compiled code: specialised variants under their own names, and numba's
on-disk cache kept coherent with the sources.

Variants. A loop or stepper specialised for one option set is made by a
factory: a closure over the option constants, so that numba prunes the
branches of absent options before compiling (no per-pair branch, none of
their code compiled). Each variant must be compiled under a name of its own
(:func:`variant`): numba names a compiled function after its module,
qualified name and a per-process counter, so two variants of one factory
compiled in different processes can get the same symbol; linked into one
stepper from the cache, one silently replaced the other (a run's result
then depended on what earlier processes had compiled). The closure must
hold plain constants only (ints, floats, strings): numba hashes the closure
into the cache key, and a closed-over dispatcher hashes differently in every
process (never a cache hit).

Coherence. numba keys a cached function on its own source file only: a
kernel that calls a function from another module keeps its cached machine
code after that other module is edited (stale code, silently). At import,
the package sources are hashed; in each cache directory the process may
use (the package's ``__pycache__`` folders, NUMBA_CACHE_DIR's mirror of the
package) whose stamp holds another hash, every cached kernel is deleted and
recompiled on use. Each directory has its own stamp: with one stamp for
all, a process under one NUMBA_CACHE_DIR stamped the sources as current and
a later process under another directory kept that directory's stale
kernels. The hash covers the compiled layers (engine/, physics/, parallel/,
this file, and any module that compiles code: ``compiled_sources``).
"""
from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

_PKG = Path(__file__).resolve().parent
_STAMP = _PKG / "__pycache__" / "sphimpact-sources.sha256"


_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_VARIANTS: dict[tuple[str, str], tuple] = {}


def variant(pyfunc, name: str, **options):
    """``njit(cache=True, **options)`` of a factory-made function under the
    unique name ``name`` (see above). The function's closure may hold plain
    constants only; ``name`` must differ for every distinct closure of the
    same module (checked: a second variant under a taken name with other
    constants is refused)."""
    from numba import njit
    if not _NAME.match(name):
        raise ValueError(f"variant name {name!r} is not an identifier")
    cells = tuple(c.cell_contents for c in (pyfunc.__closure__ or ()))
    for v in cells:
        if v is not None and not isinstance(v, (bool, int, float, str)):
            raise TypeError(f"variant {name}: closure holds a {type(v).__name__}; "
                            "close over plain constants only")
    key = (pyfunc.__module__, name)
    if key in _VARIANTS and _VARIANTS[key] != cells:
        raise ValueError(f"variant name {name!r} already names other constants in "
                         f"{pyfunc.__module__}")
    _VARIANTS[key] = cells
    pyfunc.__name__ = name
    pyfunc.__qualname__ = name
    return njit(cache=True, **options)(pyfunc)


def dim_tag(d):
    """An empty array of ndim d. Compiled functions take it (argument ``dtag``)
    and read d = dtag.ndim: each is compiled for one dimension, with d a
    compile-time constant (its small loops over components unrolled)."""
    import numpy as np
    return np.empty((0,) * d)


#: The layers whose code is compiled or read by compiled code (their module
#: constants are frozen into the kernels); any other module that compiles
#: something (``njit`` or ``variant`` in its text) counts too. Editing the
#: CLI, the scene layer, the workflow or the report keeps the cache.
COMPILED_LAYERS = ("engine", "physics", "parallel")


def compiled_sources() -> list[Path]:
    """The sources whose edit invalidates the cached kernels."""
    out = []
    for path in sorted(_PKG.rglob("*.py")):
        rel = path.relative_to(_PKG)
        if (rel.parts[0] in COMPILED_LAYERS or rel == Path("jit.py")
                or re.search(r"\bnjit\b|\bvariant\(", path.read_text(errors="replace"))):
            out.append(path)
    return out


def sources_digest() -> str:
    h = hashlib.sha256()
    for path in compiled_sources():
        h.update(str(path.relative_to(_PKG)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _cache_dirs() -> list[Path]:
    """Where numba keeps this package's kernels: in the ``__pycache__`` folders
    beside the sources (searched recursively), or under NUMBA_CACHE_DIR
    mirroring the source path (numba's user-provided locator)."""
    dirs = [_PKG]
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        dirs.append(Path(user) / str(_PKG).lstrip(os.sep))
    return dirs


def _stamp(cache: Path) -> Path:
    """The digest of the sources the kernels under ``cache`` were compiled
    from: each cache directory has its own (a process under another
    NUMBA_CACHE_DIR must not vouch for this one)."""
    return _STAMP if cache == _PKG else cache / _STAMP.name


def purge_if_stale(cache: Path, digest: str) -> bool:
    """Delete every cached kernel under ``cache`` unless its stamp is
    ``digest``, then stamp it; True when it purged."""
    stamp = _stamp(cache)
    if stamp.exists() and stamp.read_text().strip() == digest:
        return False
    if cache.is_dir():
        for f in list(cache.rglob("*.nbi")) + list(cache.rglob("*.nbc")):
            try:
                f.unlink()
            except OSError:
                pass
    stamp.parent.mkdir(parents=True, exist_ok=True)
    tmp = stamp.with_name(f"{stamp.name}.{os.getpid()}")
    tmp.write_text(digest)
    os.replace(tmp, stamp)
    return True


def ensure_coherent_cache() -> None:
    """At import: every cache directory this process may use is purged unless
    it was stamped with the current sources' digest."""
    try:
        digest = sources_digest()
    except OSError:
        return
    for cache in _cache_dirs():
        try:
            purge_if_stale(cache, digest)
        except OSError:
            # read-only install: numba falls back to its own cache locator
            pass
