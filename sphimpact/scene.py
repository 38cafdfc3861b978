"""Scene files: loading, merging, overriding, validating and serialising.

A scene is a TOML document. The built-in scene of each kind (in
``sphimpact/scenes/<kind>.toml``) is the complete set of defaults for that
kind; a user file or dict names its kind in ``[scene] kind = ...`` and is
merged on top of it, key by key, except for ``[phases]``, which replaces the
default phases entirely when given (phases are named by the user).
``--set``-style overrides are applied last.

Everything the user can get wrong raises :class:`~sphimpact.errors.InputError`
with the dotted name of the offending field and a one-line message that says
how to fix it. The result is a :class:`Scene` whose ``data`` is the fully
resolved nested dict (every key present, defaults filled, numbers as floats,
tables and keys in a canonical order), so ``to_toml()`` and
``content_hash()`` do not depend on how the input was spelled.

This module must stay light to import (no numpy, no numba): the CLI
validates scenes before it imports the engine. The integrator table
(``sphimpact.integrator.INTEGRATORS``, whose module is compiled code) is
imported only for the integrator and CFL checks, which come last.
"""
from __future__ import annotations

import copy
import difflib
import hashlib
import math
import re
import tomllib
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

from sphimpact.errors import InputError
from sphimpact.effects import EFFECTS

__all__ = [
    "BUILTIN_DIR",
    "DEFAULT_SCENE",
    "EFFECT_NAMES",
    "EOS_NAMES",
    "KINDS",
    "Scene",
    "builtin_scenes",
    "load_scene",
    "parse_overrides",
    "to_toml",
]

BUILTIN_DIR = Path(__file__).resolve().parent / "scenes"
DEFAULT_SCENE = "gas_column_1d"

#: Names of the effects a scene can imply, in assembly order. The engine
#: imports this tuple; ``[effects] disable`` entries must come from it.
EFFECT_NAMES = tuple(EFFECTS)  # effects.py describes each one

EOS_NAMES = ("perfect_gas", "tait")
INIT_NAMES = ("uniform", "hydrostatic")
SCALING_LAWS = ("none", "pfs", "cfs")
RIEMANN_NAMES = ("acoustic", "exact")
LIMITER_NAMES = ("minmod", "vanleer")


def integrators() -> dict:
    """``sphimpact.integrator.INTEGRATORS``, imported on first use (it pulls numba)."""
    from sphimpact.integrator import INTEGRATORS
    return INTEGRATORS


#: Spatial dimension of each scene kind.
_DIMS = {"gas_column_1d": 1, "shock_tube_1d": 1, "falling_patch_2d": 2}

#: Kinds whose phases must be exactly ("gas", "liquid"), and that have walls.
_TWO_PHASE_KINDS = ("gas_column_1d", "falling_patch_2d")

#: Keys of a ``[phases.<name>]`` table, in canonical order, and which are required.
_PHASE_KEYS = ("eos", "rho0", "c0", "gamma", "p_ref")
_PHASE_REQUIRED = ("rho0", "c0", "gamma")

#: Phase names a gas column must use (in phase-id order).
_GAS_COLUMN_PHASES = ("gas", "liquid")

#: Geometry segments of a gas column, bottom to top.
_GAS_COLUMN_SEGMENTS = ("gas_below", "liquid", "gas_above")

_MIN_PARTICLES_PER_SEGMENT = 4

_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")
_PHASE_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


# --------------------------------------------------------------------------
# value descriptions used in messages
# --------------------------------------------------------------------------

def _fmt(v: Any) -> str:
    """A value as it would be written in TOML, short, on one line."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        r = repr(v)
        return r if len(r) <= 60 else r[:56] + "...'"
    if isinstance(v, list):
        return "a list"
    if isinstance(v, dict):
        return "a table"
    if v is None:
        return "nothing (None)"
    return f"a {type(v).__name__} ({str(v)[:40]})"


def _got(v: Any) -> str:
    if isinstance(v, bool):
        return f"got {_fmt(v)} (a boolean)"
    return f"got {_fmt(v)}"


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _err(field: str, message: str) -> InputError:
    return InputError(field, _one_line(message))


def _suggest(word: str, choices: Iterable[str]) -> str:
    m = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean '{m[0]}'?" if m else ""


# --------------------------------------------------------------------------
# per-key specifications
# --------------------------------------------------------------------------

class _Spec:
    """Checks and normalises the value of one key."""

    def check(self, field: str, value: Any) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError


class _Num(_Spec):
    def __init__(self, unit: str, ok: Callable[[float], bool] | None = None, need: str = ""):
        self.unit = unit          # "m", "kg/m^3", ... or "" for dimensionless
        self.ok = ok
        self.need = need          # message when ``ok`` fails, e.g. "must be a positive length in m"

    def expected(self) -> str:
        return f"a number in {self.unit}" if self.unit else "a plain number (dimensionless)"

    def check(self, field, value):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            hint = ""
            if isinstance(value, str):
                hint = "; give plain SI numbers without units or quotes"
                if self.unit:
                    hint += f", in {self.unit}"
            elif isinstance(value, bool):
                hint = "; booleans are not numbers"
            raise _err(field, f"expected {self.expected()}, {_got(value)}{hint}")
        value = float(value)
        if not math.isfinite(value):
            raise _err(field, f"must be a finite number, {_got(value)}")
        if self.ok is not None and not self.ok(value):
            raise _err(field, f"{self.need} (got {_fmt(value)})")
        return value


class _Choice(_Spec):
    """One of a set of names; ``choices`` may be a callable (looked up lazily).
    ``deferred`` choices are only type-checked in the per-table pass and
    checked in full at the end (see ``_cross_checks``)."""

    def __init__(self, what: str, choices, deferred: bool = False):
        self.what = what
        self._choices = choices if callable(choices) else tuple(choices)
        self.deferred = deferred

    @property
    def choices(self) -> tuple[str, ...]:
        c = self._choices
        return tuple(c()) if callable(c) else c

    def check(self, field, value, full: bool = True):
        if not isinstance(value, str):
            opts = ", ".join(f'"{c}"' for c in self.choices)
            raise _err(field, f"expected a string, one of {opts}; {_got(value)}")
        if full and value not in self.choices:
            opts = ", ".join(f'"{c}"' for c in self.choices)
            raise _err(field, f"unknown {self.what} {_fmt(value)}; choose one of {opts}"
                              f"{_suggest(value, self.choices)}")
        return value


class _Bool(_Spec):
    def check(self, field, value):
        if not isinstance(value, bool):
            raise _err(field, f"expected true or false (a TOML boolean, unquoted), {_got(value)}")
        return value


class _Name(_Spec):
    """A scene name: used as the default output file name."""

    def check(self, field, value):
        if not isinstance(value, str):
            raise _err(field, f'expected a string (quote it: name = "..."), {_got(value)}')
        if not _NAME_RE.match(value):
            raise _err(field, "must be a file-name-safe word (letters, digits, _ . + -, "
                              f"starting with a letter or digit), {_got(value)}")
        return value


class _PhaseRef(_Spec):
    """Name of a phase; whether it exists is checked once [phases] is known."""

    def check(self, field, value):
        if not isinstance(value, str) or not value:
            raise _err(field, f'expected the name of a table in [phases] (e.g. phase = "water"), '
                              f"{_got(value)}")
        return value


class _EffectList(_Spec):
    def check(self, field, value):
        valid = ", ".join(EFFECT_NAMES)
        if not isinstance(value, list):
            raise _err(field, f'expected a list of effect names (e.g. disable = ["gravity"]), '
                              f"{_got(value)}; valid names: {valid}")
        out = []
        for item in value:
            if not isinstance(item, str) or item not in EFFECT_NAMES:
                sug = _suggest(item, EFFECT_NAMES) if isinstance(item, str) else ""
                raise _err(field, f"unknown effect {_fmt(item)}; valid names: {valid}{sug}")
            if item not in out:
                out.append(item)
        return out


class _SameTypeAs(_Spec):
    """Fallback for a key present in a built-in scene without a spec here."""

    def __init__(self, default: Any):
        self.default = default

    def check(self, field, value):
        d = self.default
        if isinstance(d, bool) or isinstance(value, bool):
            ok = isinstance(value, bool) and isinstance(d, bool)
        elif isinstance(d, (int, float)):
            ok = isinstance(value, (int, float))
            if ok and isinstance(d, float):
                value = float(value)
        else:
            ok = isinstance(value, type(d))
        if not ok:
            raise _err(field, f"expected a value like {_fmt(d)}, {_got(value)}")
        return value


def _positive(what: str, unit: str) -> _Num:
    return _Num(unit, lambda v: v > 0, f"must be a positive {what} in {unit}")


_LENGTH = _positive("length", "m")

#: Specs keyed by "table.key"; table-level layout (which keys exist for which
#: kind) comes from the built-in scenes.
_SPECS: dict[str, _Spec] = {
    "scene.name": _Name(),
    "scene.gravity": _Num("m/s^2", lambda v: v >= 0,
                          "must be >= 0 m/s^2 (a magnitude; gravity always acts along -x)"),
    "scene.init": _Choice("init", INIT_NAMES),
    "scene.scale": _Num("", lambda v: 0 < v <= 1,
                        "must be in (0, 1] (geometric scale: 1 = full scale, 1/40 = model scale)"),
    "scene.scaling_law": _Choice("scaling law", SCALING_LAWS),
    "left.phase": _PhaseRef(),
    "left.p": _positive("absolute pressure", "Pa"),
    "left.u": _Num("m/s"),
    "right.phase": _PhaseRef(),
    "right.p": _positive("absolute pressure", "Pa"),
    "right.u": _Num("m/s"),
    "geometry.gas_below": _LENGTH,
    "geometry.liquid": _LENGTH,
    "geometry.gas_above": _LENGTH,
    "geometry.length": _LENGTH,
    "geometry.interface": _Num("m"),  # 0 < interface < length, checked afterwards
    "geometry.walls": _Bool(),
    "geometry.tank_width": _LENGTH,
    "geometry.tank_height": _LENGTH,
    "geometry.patch_width": _LENGTH,
    "geometry.patch_height": _LENGTH,
    "geometry.drop_height": _LENGTH,
    "geometry.symmetry": _Bool(),
    "numerics.dx": _LENGTH,
    "numerics.t_end": _positive("time", "s"),
    "numerics.cfl": _Num(""),  # range depends on the integrator, checked afterwards
    "numerics.integrator": _Choice("integrator", integrators, deferred=True),
    "numerics.riemann": _Choice("Riemann solver", RIEMANN_NAMES),
    "numerics.muscl": _Bool(),
    "numerics.limiter": _Choice("limiter", LIMITER_NAMES),
    "numerics.renormalization": _Bool(),
    "numerics.shifting": _Bool(),
    "numerics.shifting_coefficient": _Num("", lambda v: 0 < v <= 10,
                                          "must be in (0, 10] (shifting velocity "
                                          "= coefficient * h * phase speed * grad C)"),
    "numerics.eta": _Num("", lambda v: 1.0 <= v <= 3.0,
                         "must be in [1.0, 3.0] (smoothing length h = eta * dx)"),
    "output.snapshot_every": _positive("interval of simulated time", "s"),
    "effects.disable": _EffectList(),
}

_PHASE_SPECS: dict[str, _Spec] = {
    "eos": _Choice("eos", EOS_NAMES),
    "rho0": _positive("reference density", "kg/m^3"),
    "c0": _positive("reference sound speed", "m/s"),
    "gamma": _Num("", lambda v: v > 1, "must be > 1 (polytropic exponent)"),
    "p_ref": _positive("reference pressure", "Pa"),
}

_PHASE_MISSING_HINT = {
    "rho0": "the reference density in kg/m^3",
    "c0": "the reference sound speed in m/s",
    "gamma": "the polytropic exponent (> 1)",
}


def _spec_for(path: tuple[str, ...]) -> _Spec | None:
    if len(path) == 3 and path[0] == "phases":
        return _PHASE_SPECS.get(path[2])
    if len(path) == 2:
        return _SPECS.get(".".join(path))
    return None


def default_eos(phase_name: str) -> str:
    """EOS used when a phase table omits ``eos``."""
    low = phase_name.lower()
    return "tait" if ("liquid" in low or "water" in low) else "perfect_gas"


# --------------------------------------------------------------------------
# built-in scenes
# --------------------------------------------------------------------------

_RAW_CACHE: dict[str, tuple[dict, str]] = {}


def _first_comment(text: str) -> str:
    for line in text.splitlines():
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            return s.lstrip("#").strip()
        return ""
    return ""


def _builtin_names() -> list[str]:
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.toml"))


def _raw_builtin(name: str) -> tuple[dict, str]:
    """Parsed TOML of a built-in scene and its description (a deep copy)."""
    if name not in _RAW_CACHE:
        text = (BUILTIN_DIR / f"{name}.toml").read_text(encoding="utf-8")
        _RAW_CACHE[name] = (tomllib.loads(text), _first_comment(text))
    data, desc = _RAW_CACHE[name]
    return copy.deepcopy(data), desc


def _kinds() -> tuple[str, ...]:
    """Scene kinds: a built-in scene named after each kind holds its defaults."""
    out = []
    for name in _builtin_names():
        data, _ = _raw_builtin(name)
        if data.get("scene", {}).get("kind") == name:
            out.append(name)
    return tuple(out)


KINDS = _kinds()


# --------------------------------------------------------------------------
# TOML serialisation
# --------------------------------------------------------------------------

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
_ESCAPES = {"\\": "\\\\", '"': '\\"', "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def _toml_str(s: str) -> str:
    out = []
    for ch in s:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_key(k: str) -> str:
    if not isinstance(k, str):
        raise TypeError(f"TOML keys must be strings, got {k!r}")
    return k if _BARE_KEY.match(k) else _toml_str(k)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # shortest repr that round-trips; always has '.' or 'e'
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        if not v:
            return "{}"
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} value {v!r} as TOML")


def _emit_table(lines: list[str], path: list[str], table: Mapping) -> None:
    scalars = [(k, v) for k, v in table.items() if not isinstance(v, Mapping)]
    subs = [(k, v) for k, v in table.items() if isinstance(v, Mapping)]
    if path and (scalars or not subs):
        if lines:
            lines.append("")
        lines.append("[" + ".".join(_toml_key(p) for p in path) + "]")
    for k, v in scalars:
        lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
    for k, v in subs:
        _emit_table(lines, path + [k], v)


def to_toml(data: Mapping) -> str:
    """Serialise nested tables of str/float/int/bool/lists as TOML.

    ``tomllib.loads(to_toml(d)) == d`` for such data (floats use ``repr``).
    Key order is preserved, so equal resolved scenes give identical text.
    """
    lines: list[str] = []
    _emit_table(lines, [], data)
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# the Scene
# --------------------------------------------------------------------------

class Scene:
    """A fully resolved, validated scene. Build it with :func:`load_scene`.

    ``data`` is the nested dict (every key present, defaults filled); treat it
    as read-only (use :meth:`with_overrides` to derive a modified scene).
    """

    def __init__(self, data: dict, *, source: str | None = None, description: str = ""):
        self.data = data
        self.source = source            # built-in name, file path, or None (dict)
        self.description = description  # first comment line of the scene file

    # -- identity ----------------------------------------------------------
    @property
    def kind(self) -> str:
        return self.data["scene"]["kind"]

    @property
    def name(self) -> str:
        return self.data["scene"]["name"]

    @property
    def dim(self) -> int:
        return _DIMS.get(self.kind, 1)

    @property
    def phases(self) -> list[str]:
        """Phase names in phase-id order."""
        if self.kind == "shock_tube_1d":
            out = []
            for side in ("left", "right"):
                p = self.data[side]["phase"]
                if p not in out:
                    out.append(p)
            return out
        if self.kind in _TWO_PHASE_KINDS:
            return list(_GAS_COLUMN_PHASES)
        return list(self.data.get("phases", {}))

    def phase(self, name: str) -> dict:
        """The ``[phases.<name>]`` table."""
        return self.data["phases"][name]

    # -- access ------------------------------------------------------------
    def get(self, key: str, default: Any = ...) -> Any:
        """Value at a dotted key, e.g. ``scene.get("numerics.dx")``."""
        node: Any = self.data
        for part in key.split("."):
            if not isinstance(node, Mapping) or part not in node:
                if default is not ...:
                    return default
                raise KeyError(key)
            node = node[part]
        return node

    def to_dict(self) -> dict:
        return copy.deepcopy(self.data)

    # -- serialisation -----------------------------------------------------
    def to_toml(self) -> str:
        """Canonical TOML of the resolved scene (round-trips through tomllib)."""
        return to_toml(self.data)

    def content_hash(self) -> str:
        """sha256 (hex) of the canonical TOML."""
        return hashlib.sha256(self.to_toml().encode("utf-8")).hexdigest()

    # -- physics switches --------------------------------------------------
    def implied_effects(self) -> list[str]:
        """Effects the scene implies, in assembly order, minus ``effects.disable``."""
        d = self.data
        eff = []
        if d["scene"]["gravity"] > 0:
            eff.append("gravity")
        if self.kind in _TWO_PHASE_KINDS or d.get("geometry", {}).get("walls", False):
            eff.append("walls")
        if len(self.phases) >= 2:
            eff.append("interface")
        for name in ("muscl", "renormalization", "shifting"):
            if d["numerics"].get(name, False):
                eff.append(name)
        disabled = set(d.get("effects", {}).get("disable", []))
        return [e for e in eff if e not in disabled]

    # -- derivation --------------------------------------------------------
    def with_overrides(self, overrides) -> "Scene":
        """A new validated scene with ``overrides`` (as for :func:`load_scene`) applied."""
        s = load_scene(self.data, overrides)
        s.source, s.description = self.source, self.description
        return s

    def __eq__(self, other):
        return isinstance(other, Scene) and self.data == other.data

    __hash__ = None  # mutable

    def __repr__(self):
        return f"Scene(kind={self.kind!r}, name={self.name!r}, hash={self.content_hash()[:12]})"


def builtin_scenes() -> dict[str, Scene]:
    """All built-in scenes by name (fresh objects on every call)."""
    return {name: load_scene(name) for name in _builtin_names()}


# --------------------------------------------------------------------------
# overrides
# --------------------------------------------------------------------------

def _parse_literal(text: str) -> Any:
    """A TOML literal (``0.0625``, ``true``, ``"rk4"``, ``[1, 2]``), else the bare string."""
    s = text.strip()
    try:
        d = tomllib.loads(f"v = {s}")
    except tomllib.TOMLDecodeError:
        return s
    if set(d) != {"v"}:
        return s
    return d["v"]


def _flatten(prefix: tuple[str, ...], d: Mapping, out: list) -> None:
    for k, v in d.items():
        parts = tuple(p.strip() for p in str(k).split("."))
        if isinstance(v, Mapping):
            _flatten(prefix + parts, v, out)  # an empty table is a no-op
        else:
            out.append((prefix + parts, v, None))


def parse_overrides(overrides) -> list[tuple[tuple[str, ...], Any, str | None]]:
    """Normalise overrides to ``[(path, value, raw_text_or_None), ...]``.

    Accepts ``"a.b.c=value"`` strings (or a list of them, as from ``--set``),
    a flat dict with dotted keys, or a nested dict.
    """
    if overrides is None:
        return []
    if isinstance(overrides, str):
        overrides = [overrides]
    out: list = []
    if isinstance(overrides, Mapping):
        _flatten((), overrides, out)
    else:
        for item in overrides:
            if isinstance(item, Mapping):
                _flatten((), item, out)
                continue
            if not isinstance(item, str) or "=" not in item:
                raise _err("--set", f"expected KEY=VALUE with a dotted key, e.g. numerics.dx=0.0625; "
                                    f"got {_fmt(item)}")
            key, raw = item.split("=", 1)
            out.append((tuple(p.strip() for p in key.strip().split(".")), _parse_literal(raw), raw.strip()))
    for path, _, raw in out:
        if not path or any(not p for p in path):
            shown = ".".join(path)
            raise _err("--set", f"bad key {shown!r}: use a dotted key such as numerics.dx")
    return out


def _coerce_override(path: tuple[str, ...], value: Any, raw: str | None) -> Any:
    """Make --set text friendlier: strings stay strings, 'a,b' is a list."""
    if raw is None:
        return value
    spec = _spec_for(path)
    if isinstance(spec, (_Name, _PhaseRef, _Choice)) and not isinstance(value, str):
        return raw  # e.g. scene.name=2024 means the string "2024"
    if isinstance(spec, _EffectList) and isinstance(value, str):
        return [p.strip() for p in value.split(",") if p.strip()]
    return value


def _apply_overrides(data: dict, items) -> set[str]:
    touched = set()
    for path, value, raw in items:
        field = ".".join(path)
        node = data
        for i, seg in enumerate(path[:-1]):
            nxt = node.get(seg)
            if nxt is None:
                # New tables: validation rejects them unless they are phases.
                nxt = node[seg] = {}
            elif not isinstance(nxt, dict):
                parent = ".".join(path[: i + 1])
                raise _err(field, f"unknown key; {parent} is a value, not a table")
            node = nxt
        node[path[-1]] = _coerce_override(path, value, raw)
        touched.add(field)
    return touched


# --------------------------------------------------------------------------
# loading
# --------------------------------------------------------------------------

def _read_file(path: Path) -> tuple[dict, str]:
    shown = str(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise _err(shown, "scene file not found; give a built-in scene name "
                          f"({', '.join(_builtin_names())}) or the path of a TOML file") from None
    except IsADirectoryError:
        raise _err(shown, "is a directory, not a scene file") from None
    except OSError as e:
        raise _err(shown, f"cannot read scene file: {e.strerror or e}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise _err(shown, f"not UTF-8 text (byte {e.start}); save the scene file as UTF-8") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise _err(shown, f"TOML syntax error: {e}") from None
    return data, _first_comment(text)


def _source_layer(source) -> tuple[dict, str | None, str, bool]:
    """(user data, source label, description, is_builtin)."""
    if source is None:
        source = DEFAULT_SCENE
    if isinstance(source, Scene):
        return copy.deepcopy(source.data), source.source, source.description, False
    if isinstance(source, Mapping):
        return copy.deepcopy(dict(source)), None, "", False
    if isinstance(source, str) and source in _builtin_names():
        data, desc = _raw_builtin(source)
        return data, source, desc, True
    if isinstance(source, (str, Path)):
        path = Path(source)
        if isinstance(source, str) and not path.exists() and path.suffix == "" and "/" not in source:
            raise _err(str(source), "no such built-in scene or file; built-in scenes: "
                                    f"{', '.join(_builtin_names())}{_suggest(source, _builtin_names())}")
        data, desc = _read_file(path)
        return data, str(path), desc, False
    raise TypeError(f"load_scene: cannot load a scene from {type(source).__name__}")


def _kind_of(data: dict) -> str:
    kinds = ", ".join(f'"{k}"' for k in KINDS)
    sc = data.get("scene")
    if sc is None:
        raise _err("scene.kind", f"missing; start the file with [scene] and kind = one of {kinds}")
    if not isinstance(sc, dict):
        raise _err("scene", f"must be a table ([scene]), {_got(sc)}")
    if "kind" not in sc:
        raise _err("scene.kind", f"missing; set kind = one of {kinds} in [scene]")
    kind = sc["kind"]
    if not isinstance(kind, str):
        raise _err("scene.kind", f"expected a string, one of {kinds}; {_got(kind)}")
    if kind not in KINDS:
        raise _err("scene.kind", f"unknown scene kind {_fmt(kind)}; known kinds: {kinds}"
                                 f"{_suggest(kind, KINDS)}")
    return kind


def _merge(base: dict, top: Mapping, replace: tuple[str, ...] = ()) -> dict:
    out = copy.deepcopy(base)
    for k, v in top.items():
        if k not in replace and isinstance(v, Mapping) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def load_scene(source=None, overrides=None) -> Scene:
    """Load, merge, override and validate a scene.

    ``source``: None (the default scene, gas_column_1d), a built-in scene name,
    a path to a TOML file (str or Path), a dict, or a :class:`Scene`.
    ``overrides``: ``["numerics.dx=0.0625", ...]`` (values are TOML literals,
    falling back to bare strings), ``{"numerics.dx": 0.0625}`` or a nested dict.
    Raises :class:`InputError` on any bad input.
    """
    user, label, description, is_builtin = _source_layer(source)
    items = parse_overrides(overrides)
    kind = _kind_of(user)
    for path, value, _ in items:
        if path == ("scene", "kind") and value != kind:
            raise _err("scene.kind", f"cannot be changed by an override (scene is {kind!r}); "
                                     f"load the built-in scene {value!r} or a file with that kind instead")

    base, base_desc = _raw_builtin(kind)
    if is_builtin:
        merged = user
    else:
        merged = _merge(base, user, replace=("phases",))
        # A user file that does not name its scene is named after the file.
        if label is not None and isinstance(user.get("scene"), dict) and "name" not in user["scene"]:
            stem = re.sub(r"[^A-Za-z0-9_.+-]", "_", Path(label).stem).lstrip("_.+-")
            if stem:
                merged["scene"]["name"] = stem
    _apply_overrides(merged, items)
    data = _validate(kind, merged, base)
    return Scene(data, source=label, description=description or base_desc)


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------

def _unknown_key(field: str, key: str, table: str, known: Iterable[str], layout: dict,
                 kind: str) -> InputError:
    known = sorted(known)
    others = [k for k in KINDS if k != kind and key in _raw_builtin(k)[0].get(table, {})]
    if others:
        return _err(field, f"unknown key for kind {kind!r} (only used by {', '.join(others)}); "
                           f"known keys in [{table}]: {', '.join(known)}")
    sug = _suggest(key, known)
    if not sug:  # maybe it belongs to another table
        homes = [t for t, keys in layout.items()
                 if t != "phases" and isinstance(keys, dict) and key in keys]
        if homes:
            sug = f"; did you mean '{homes[0]}.{key}'?"
    return _err(field, f"unknown key; known keys in [{table}]: {', '.join(known)}{sug}")


def _validate(kind: str, data: dict, base: dict) -> dict:
    """Check ``data`` (merged, overridden) against the layout of ``base``;
    return the canonical resolved dict."""
    tables = list(base)  # canonical table order
    for t, v in data.items():
        if t not in base:
            kind_note = f" for kind {kind!r}" if any(t in _raw_builtin(k)[0] for k in KINDS) else ""
            if not isinstance(v, dict):
                homes = [bt for bt, keys in base.items()
                         if bt != "phases" and isinstance(keys, dict) and t in keys]
                hint = f"; did you mean '{homes[0]}.{t}'?" if homes else _suggest(t, tables)
                raise _err(t, f"unknown top-level key{kind_note}; settings go in tables: "
                              f"{', '.join(sorted(tables))}{hint}")
            raise _err(t, f"unknown table{kind_note}; known tables: {', '.join(sorted(tables))}"
                          f"{_suggest(t, tables)}")
        if not isinstance(v, dict):
            raise _err(t, f"must be a table ([{t}]), {_got(v)}")

    out: dict = {}
    for t in tables:
        if t == "phases":
            out[t] = _validate_phases(kind, data.get(t, {}))
            continue
        given = data.get(t, {})
        for k in given:
            if k not in base[t]:
                raise _unknown_key(f"{t}.{k}", k, t, base[t], base, kind)
        tab = {}
        for k, default in base[t].items():
            field = f"{t}.{k}"
            value = given.get(k, default)
            if field == "scene.kind":
                tab[k] = value  # checked already
                continue
            spec = _SPECS.get(field) or _SameTypeAs(default)
            if isinstance(spec, _Choice) and spec.deferred:
                tab[k] = spec.check(field, value, full=False)
            else:
                tab[k] = spec.check(field, value)
        out[t] = tab

    _cross_checks(kind, out)
    # Canonical phase order: phases in use (phase-id order), then the rest sorted.
    in_use = Scene(out).phases
    ordered = {n: out["phases"][n] for n in in_use if n in out["phases"]}
    for n in sorted(out["phases"]):
        ordered.setdefault(n, out["phases"][n])
    out["phases"] = ordered
    return out


def _validate_phases(kind: str, phases: Any) -> dict:
    if not isinstance(phases, dict):
        raise _err("phases", f"must be a table of phase tables such as [phases.gas], {_got(phases)}")
    out = {}
    for name, tab in phases.items():
        field = f"phases.{name}"
        if not _PHASE_NAME_RE.match(name):
            raise _err(field, "phase names must start with a letter and use only letters, digits and _")
        if not isinstance(tab, dict):
            raise _err(field, f"must be a table ([{field}]) with rho0, c0 and gamma, {_got(tab)}")
        if kind in _TWO_PHASE_KINDS and name not in _GAS_COLUMN_PHASES:
            raise _err(field, f"unknown phase for {kind}, which uses exactly the phases "
                              f"'gas' and 'liquid'; remove or rename [{field}]"
                              f"{_suggest(name, _GAS_COLUMN_PHASES)}")
        for k in tab:
            if k not in _PHASE_SPECS:
                raise _err(f"{field}.{k}", f"unknown key; known keys in [{field}]: "
                                           f"{', '.join(sorted(_PHASE_SPECS))}{_suggest(k, _PHASE_SPECS)}")
        res = {}
        for k in _PHASE_KEYS:
            if k in tab:
                res[k] = _PHASE_SPECS[k].check(f"{field}.{k}", tab[k])
            elif k == "eos":
                res[k] = default_eos(name)
            elif k in _PHASE_REQUIRED:
                raise _err(f"{field}.{k}", f"missing; give {_PHASE_MISSING_HINT[k]} in [{field}]")
        if "p_ref" in res and res["eos"] != "tait":
            raise _err(f"{field}.p_ref", f'only allowed for eos = "tait" (this phase is '
                                         f'"{res["eos"]}"); remove p_ref or set eos = "tait"')
        out[name] = res
    if kind in _TWO_PHASE_KINDS:
        for name in _GAS_COLUMN_PHASES:
            if name not in out:
                raise _err(f"phases.{name}", f"missing; {kind} needs the phases 'gas' and "
                                             f"'liquid': add [phases.{name}] with rho0, c0 and gamma")
    if not out:
        raise _err("phases", "no phases defined; add tables such as [phases.water] with rho0, c0 and gamma")
    return out


def _falling_patch_checks(geo: dict, num: dict, sc: dict) -> list:
    """The patch must fit in the tank with gas all round it; dx must divide
    every length (particles sit on one lattice); returns the segments that
    bound dx."""
    W, H = geo["tank_width"], geo["tank_height"]
    w, hp, z0 = geo["patch_width"], geo["patch_height"], geo["drop_height"]
    if w >= W:
        raise _err("geometry.patch_width", f"must be smaller than geometry.tank_width = {W!r} m "
                                           f"(got {w!r}): gas must surround the patch")
    if z0 + hp >= H:
        raise _err("geometry.drop_height", f"patch top (drop_height + patch_height = "
                                           f"{z0 + hp:.6g} m) must lie below geometry.tank_height "
                                           f"= {H!r} m")
    if sc["init"] != "uniform":
        raise _err("scene.init", 'falling_patch_2d starts at rest at uniform p0 (the patch is in '
                                 'free fall); set init = "uniform"')
    dx = num["dx"]
    half = 0.5 if geo["symmetry"] else 1.0
    lengths = {"geometry.tank_width": W * half, "geometry.tank_height": H,
               "geometry.patch_width": w * half, "geometry.patch_height": hp,
               "geometry.drop_height": z0, "geometry.tank_width - geometry.patch_width":
               (W - w) * half, "geometry.tank_height - drop_height - patch_height": H - z0 - hp}
    for name, length in lengths.items():
        n = round(length / dx)
        if abs(n * dx - length) > 1e-9 * length:
            what = f"half of {name}" if half < 1 and "width" in name else name
            raise _err("numerics.dx", f"must divide every length of the tank and the patch "
                                      f"({what} = {length:.6g} m is not a multiple of {dx!r} m)")
    return [(k, v) for k, v in lengths.items() if k != "geometry.tank_width"]


def _cross_checks(kind: str, d: dict) -> None:
    phases = d["phases"]
    geo = d["geometry"]
    num = d["numerics"]

    if kind == "shock_tube_1d":
        for side in ("left", "right"):
            p = d[side]["phase"]
            if p not in phases:
                raise _err(f"{side}.phase", f"no phase named {p!r} in [phases]; defined phases: "
                                            f"{', '.join(phases)}{_suggest(p, phases)}")
        length, x0 = geo["length"], geo["interface"]
        if not (0 < x0 < length):
            raise _err("geometry.interface", f"must lie strictly inside the tube, "
                                             f"0 < interface < geometry.length = {length!r} m "
                                             f"(got {x0!r})")
        segments = [("geometry.interface", x0), ("geometry.length - geometry.interface", length - x0)]
    elif kind == "gas_column_1d":
        segments = [(f"geometry.{k}", geo[k]) for k in _GAS_COLUMN_SEGMENTS]
    elif kind == "falling_patch_2d":
        segments = _falling_patch_checks(geo, num, d["scene"])
    else:  # pragma: no cover - a future kind without a rule
        segments = [(f"geometry.{k}", v) for k, v in geo.items()
                    if isinstance(v, float) and not isinstance(v, bool)]

    if segments:
        seg_name, seg = min(segments, key=lambda s: s[1])
        limit = seg / _MIN_PARTICLES_PER_SEGMENT
        if num["dx"] > limit * (1 + 1e-12):
            raise _err("numerics.dx", f"too coarse: need at least {_MIN_PARTICLES_PER_SEGMENT} "
                                      f"particles in the smallest segment ({seg_name} = {seg:.6g} m), "
                                      f"so dx <= {limit:.10g} m (got {num['dx']!r})")

    _SPECS["numerics.integrator"].check("numerics.integrator", num["integrator"])
    table = integrators()[num["integrator"]]
    cfl = num["cfl"]
    dim = _DIMS.get(kind, 1)
    muscl = bool(num.get("muscl", True))
    cmax = table.cfl_limit(dim, muscl)
    if not (0 < cfl <= cmax):
        where = (" in 1D" if dim == 1 else f" in {dim}D") + (
            "" if muscl else " without MUSCL") + " (measured stability limit)"
        default = table.cfl_default if dim == 1 else _raw_builtin(kind)[0]["numerics"]["cfl"]
        raise _err("numerics.cfl", f"must be in (0, {cmax!r}] for integrator "
                                   f"'{table.name}'{where} (got {cfl!r}); the default is "
                                   f"{default!r}")
