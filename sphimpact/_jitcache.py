"""Keep numba's on-disk cache coherent with the sources.

numba keys a cached function on its own source file only: a kernel that
calls a function from another module keeps its cached machine code after
that other module is edited (stale code, silently). At import, the package
sources are hashed; when the hash differs from the one stored beside the
cache, every cached kernel of the package is deleted and recompiled on use.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

_PKG = Path(__file__).resolve().parent
_STAMP = _PKG / "__pycache__" / "sphimpact-sources.sha256"


def sources_digest() -> str:
    h = hashlib.sha256()
    for path in sorted(_PKG.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _cache_dirs() -> list[Path]:
    """Where numba keeps this package's kernels: beside the sources, or under
    NUMBA_CACHE_DIR mirroring the source path (numba's user-provided locator)."""
    dirs = [_PKG / "__pycache__"]
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        dirs.append(Path(user) / str(_PKG).lstrip(os.sep))
    return dirs


def ensure_coherent_cache() -> None:
    try:
        digest = sources_digest()
        if _STAMP.exists() and _STAMP.read_text().strip() == digest:
            return
        for cache in _cache_dirs():
            if cache.is_dir():
                for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
                    try:
                        f.unlink()
                    except OSError:
                        pass
        cache = _PKG / "__pycache__"
        cache.mkdir(exist_ok=True)
        tmp = _STAMP.with_name(f"{_STAMP.name}.{os.getpid()}")
        tmp.write_text(digest)
        os.replace(tmp, _STAMP)
    except OSError:
        # read-only install: numba falls back to its own cache locator
        pass
