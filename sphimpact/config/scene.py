"""Scene files: loading, merging, overriding, validating and serialising.

A scene is a TOML document. The built-in scene of each kind
(``cases/<kind>.toml``) is the complete set of defaults for that kind; a user
file or dict names its kind in ``[scene] kind = ...`` and is merged on top of
it, key by key, except for ``[phases]``, which replaces the default phases
entirely when given (phases are named by the user). ``--set``-style
overrides are applied last.

Which keys exist comes from the kind's built-in scene plus the keys of the
effects (physics/effects.py; an effect key missing from the kind's TOML is
optional: valid, and kept only when given). How a key is checked comes from
the generic specs below, the kind's case (``Case.specs``, ``Case.check``)
and the effect entries. Everything the user can get wrong raises
:class:`~sphimpact.errors.InputError` with the dotted name of the offending
field and a one-line message that says how to fix it. The result is a
:class:`Scene` whose ``data`` is the fully resolved nested dict (every key
present, defaults filled, numbers as floats, tables and keys in a canonical
order), so ``to_toml()`` and ``content_hash()`` do not depend on how the
input was spelled.

This module must stay light to import (no numpy, no numba): the CLI
validates scenes before it imports the engine. The integrator table
(``sphimpact.engine.integrator.INTEGRATORS``, standard library only) is
looked up for the integrator and CFL checks, which come last.
"""
from __future__ import annotations

import copy
import hashlib
import re
import tomllib
from pathlib import Path
from typing import Any, Iterable, Mapping

from sphimpact.cases import CASE_DIR, get_case, kinds
from sphimpact.config.specs import (LENGTH, Bool, Choice, Name, NameList, Num, PhaseRef,
                                    SameTypeAs, Spec, err, fmt, got, positive, suggest)
from sphimpact.config.checks import CHECK_KEYS
from sphimpact.config.refine import check_refine, refine_keys
from sphimpact.config.toml import to_toml
from sphimpact.errors import InputError
from sphimpact.physics.effects import EFFECT_NAMES, EFFECTS, effect_keys, muscl_on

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

BUILTIN_DIR = CASE_DIR
DEFAULT_SCENE = "gas_column_1d"

EOS_NAMES = ("perfect_gas", "tait")
INIT_NAMES = ("uniform", "hydrostatic")
SCALING_LAWS = ("none", "pfs", "cfs")
RIEMANN_NAMES = ("acoustic", "exact")


def integrators() -> dict:
    """``sphimpact.engine.integrator.INTEGRATORS`` (the Butcher tables)."""
    from sphimpact.engine.integrator import INTEGRATORS
    return INTEGRATORS


#: Keys of a ``[phases.<name>]`` table, in canonical order, and which are required.
_PHASE_KEYS = ("eos", "rho0", "c0", "gamma", "p_ref", "p_cavitation", "dissipation_limiter",
               "max_mass_ratio", "wall_muscl")
_PHASE_REQUIRED = ("rho0", "c0", "gamma")

_PHASE_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")

#: Specs of the keys every kind may have, keyed by "table.key"; the kind's keys
#: come from its case (Case.specs), the effects' keys from physics/effects.py.
#: Which keys a kind has comes from its built-in scene.
_SPECS: dict[str, Spec] = {
    "scene.name": Name(),
    "scene.init": Choice("init", INIT_NAMES),
    "scene.scale": Num("", lambda v: 0 < v <= 1,
                       "must be in (0, 1] (geometric scale: 1 = full scale, 1/40 = model scale)"),
    "scene.scaling_law": Choice("scaling law", SCALING_LAWS),
    "numerics.dx": LENGTH,
    "numerics.t_end": positive("time", "s"),
    "numerics.cfl": Num(""),  # range depends on the integrator, checked afterwards
    "numerics.integrator": Choice("integrator", lambda: integrators(), deferred=True),
    "numerics.riemann": Choice("Riemann solver", RIEMANN_NAMES),
    "numerics.eta": Num("", lambda v: 1.0 <= v <= 3.0,
                        "must be in [1.0, 3.0] (smoothing length h = eta * dx)"),
    "output.snapshot_every": positive("interval of simulated time", "s"),
    "effects.disable": NameList("effect", lambda: EFFECT_NAMES, 'disable = ["gravity"]'),
}

_PHASE_SPECS: dict[str, Spec] = {
    "eos": Choice("eos", EOS_NAMES),
    "rho0": positive("reference density", "kg/m^3"),
    "c0": positive("reference sound speed", "m/s"),
    "gamma": Num("", lambda v: v > 1, "must be > 1 (polytropic exponent)"),
    # 0: gauge pressures, zero at a free surface (liquid-only scenes, docs/METHOD.md §3.8)
    "p_ref": Num("Pa", lambda v: v >= 0,
                 "must be a reference pressure >= 0 Pa (0: gauge pressures, for a liquid "
                 "with a free surface)"),
    # the cavitation effect (physics/eos.py, docs/METHOD.md §3.6); below the rest
    # pressure (checked by the effect, physics/effects._check_cavitation)
    "p_cavitation": Num("Pa", lambda v: v >= 0,
                        "must be an absolute pressure >= 0 Pa (e.g. 2339 Pa, water's vapour "
                        "pressure at 20 C)"),
    # the low_dissipation effect (physics/riemann.acoustic_star_lim, docs/METHOD.md §2.3)
    "dissipation_limiter": Num("", lambda v: v > 0,
                               "must be > 0: eta in beta = min(eta max(u_L - u_R, 0), c) "
                               "(Zhang, Hu & Adams 2017 use 3)"),
    # the mass_ratio_limit effect (physics/fluxes.py, docs/METHOD.md §2.8)
    "max_mass_ratio": Num("", lambda v: v > 1,
                          "must be > 1: a same-phase pair whose masses differ by more than "
                          "this factor exchanges no mass (e.g. 16)"),
    # the wall_muscl effect per phase (physics/fluxes.contact_loop, docs/METHOD.md §3.2):
    # false keeps this phase's wall pairs first order under numerics.wall_muscl
    "wall_muscl": Bool(),
}

#: Phase keys of a Tait liquid only, and why a gas has none.
_LIQUID_ONLY = {"p_cavitation": "whose pressure stays > 0",
                "dissipation_limiter": "which needs the upwind dissipation to capture its shocks"}

_PHASE_MISSING_HINT = {
    "rho0": "the reference density in kg/m^3",
    "c0": "the reference sound speed in m/s",
    "gamma": "the polytropic exponent (> 1)",
}


def _spec(kind: str, field: str) -> Spec | None:
    """The spec of a "table.key" for a kind: the case's, an effect's, or generic."""
    case = get_case(kind)
    if field in case.specs:
        return case.specs[field]
    keys = effect_keys()
    if field in keys:
        return keys[field].spec
    if field in CHECK_KEYS:
        return CHECK_KEYS[field].spec
    if field.startswith("refine.") and case.refinable:
        return refine_keys(case.dim).get(field)
    return _SPECS.get(field)


def _spec_for(kind: str, path: tuple[str, ...]) -> Spec | None:
    if len(path) == 3 and path[0] == "phases":
        return _PHASE_SPECS.get(path[2])
    if len(path) == 2:
        return _spec(kind, ".".join(path))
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


#: Scene kinds (cases/*.py); each has a built-in scene of its name holding its defaults.
KINDS = kinds()


def _optional_keys(kind: str, base: dict) -> dict[str, list[str]]:
    """Effect keys missing from a kind's built-in scene, per table (in
    registry order), the health checks' keys (config/checks.py) and the
    [refine] keys of a refinable kind (config/refine.py): valid there, kept
    only when given."""
    out: dict[str, list[str]] = {}
    case = get_case(kind)
    paths = (list(effect_keys()) + list(CHECK_KEYS)
             + (list(refine_keys(case.dim)) if case.refinable else []))
    for path in paths:
        t, k = path.split(".", 1)
        if k not in base.get(t, {}):
            out.setdefault(t, []).append(k)
    return out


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
    def case(self):
        """The scene kind's :class:`~sphimpact.cases.base.Case`."""
        return get_case(self.kind)

    @property
    def name(self) -> str:
        return self.data["scene"]["name"]

    @property
    def dim(self) -> int:
        return self.case.dim

    @property
    def phases(self) -> list[str]:
        """Phase names in phase-id order."""
        return self.case.phases(self.data)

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
        """Effects the scene implies (each effect's rule, physics/effects.py), in
        assembly order, minus ``effects.disable``."""
        disabled = set(self.data.get("effects", {}).get("disable", []))
        return [e.name for e in EFFECTS if e.implied(self) and e.name not in disabled]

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
                raise err("--set", f"expected KEY=VALUE with a dotted key, e.g. numerics.dx=0.0625; "
                                   f"got {fmt(item)}")
            key, raw = item.split("=", 1)
            out.append((tuple(p.strip() for p in key.strip().split(".")), _parse_literal(raw), raw.strip()))
    for path, _, raw in out:
        if not path or any(not p for p in path):
            shown = ".".join(path)
            raise err("--set", f"bad key {shown!r}: use a dotted key such as numerics.dx")
    return out


def _coerce_override(kind: str, path: tuple[str, ...], value: Any, raw: str | None) -> Any:
    """Make --set text friendlier: strings stay strings, 'a,b' is a list."""
    if raw is None:
        return value
    spec = _spec_for(kind, path)
    if isinstance(spec, (Name, PhaseRef, Choice)) and not isinstance(value, str):
        return raw  # e.g. scene.name=2024 means the string "2024"
    if isinstance(spec, NameList) and isinstance(value, str):
        return [p.strip() for p in value.split(",") if p.strip()]
    return value


def _apply_overrides(kind: str, data: dict, items) -> set[str]:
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
                raise err(field, f"unknown key; {parent} is a value, not a table")
            node = nxt
        node[path[-1]] = _coerce_override(kind, path, value, raw)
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
        raise err(shown, "scene file not found; give a built-in scene name "
                         f"({', '.join(_builtin_names())}) or the path of a TOML file") from None
    except IsADirectoryError:
        raise err(shown, "is a directory, not a scene file") from None
    except OSError as e:
        raise err(shown, f"cannot read scene file: {e.strerror or e}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise err(shown, f"not UTF-8 text (byte {e.start}); save the scene file as UTF-8") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise err(shown, f"TOML syntax error: {e}") from None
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
            raise err(str(source), "no such built-in scene or file; built-in scenes: "
                                   f"{', '.join(_builtin_names())}{suggest(source, _builtin_names())}")
        data, desc = _read_file(path)
        return data, str(path), desc, False
    raise TypeError(f"load_scene: cannot load a scene from {type(source).__name__}")


def _kind_of(data: dict) -> str:
    names = ", ".join(f'"{k}"' for k in KINDS)
    sc = data.get("scene")
    if sc is None:
        raise err("scene.kind", f"missing; start the file with [scene] and kind = one of {names}")
    if not isinstance(sc, dict):
        raise err("scene", f"must be a table ([scene]), {got(sc)}")
    if "kind" not in sc:
        raise err("scene.kind", f"missing; set kind = one of {names} in [scene]")
    kind = sc["kind"]
    if not isinstance(kind, str):
        raise err("scene.kind", f"expected a string, one of {names}; {got(kind)}")
    get_case(kind)   # an unknown kind: InputError naming scene.kind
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
            raise err("scene.kind", f"cannot be changed by an override (scene is {kind!r}); "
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
    _apply_overrides(kind, merged, items)
    _read_motion_file(merged, label)
    data = _validate(kind, merged, base)
    return Scene(data, source=label, description=description or base_desc)


def _read_motion_file(data: dict, label: str | None) -> None:
    """``wall_motion.file``: a table of (time s, displacement m) rows (CSV or
    whitespace-separated, ``#`` comments, an optional header line), read into
    ``wall_motion.times`` and ``displacements`` so that the resolved scene,
    and its content hash, hold the motion itself rather than a file name. A
    relative path is taken from the scene file's folder (else the current one)."""
    wm = data.get("wall_motion")
    if not isinstance(wm, dict) or "file" not in wm:
        return
    name = wm.pop("file")
    if not isinstance(name, str) or not name:
        raise err("wall_motion.file", f"expected the path of a table file of time, "
                                      f"displacement rows, {got(name)}")
    path = Path(name)
    if not path.is_absolute() and label is not None and Path(label).exists():
        path = Path(label).parent / path
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise err("wall_motion.file", f"cannot read {name!r}: {e.strerror or e}; give the path "
                                      "of a table of time (s), displacement (m) rows") from None
    times, disp = [], []
    header = False
    for k, line in enumerate(text.splitlines(), 1):
        row = line.split("#", 1)[0].replace(",", " ").split()
        if not row:
            continue
        try:
            t, s_ = (float(v) for v in row)
        except ValueError:
            if not times and not header:
                header = True             # one header line before the data
                continue
            raise err("wall_motion.file", f"line {k} of {name!r}: expected two numbers "
                                          f"(time s, displacement m), got {line.strip()!r}") from None
        times.append(t)
        disp.append(s_)
    if "times" in wm or "displacements" in wm:
        raise err("wall_motion.file", "give either file or times and displacements, not both")
    wm["times"], wm["displacements"] = times, disp


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------

def _unknown_key(field: str, key: str, table: str, known: Iterable[str], layout: dict,
                 kind: str) -> InputError:
    known = sorted(known)
    others = [k for k in KINDS if k != kind and key in _raw_builtin(k)[0].get(table, {})]
    if others:
        return err(field, f"unknown key for kind {kind!r} (only used by {', '.join(others)}); "
                          f"known keys in [{table}]: {', '.join(known)}")
    sug = suggest(key, known)
    if not sug:  # maybe it belongs to another table
        homes = [t for t, keys in layout.items()
                 if t != "phases" and isinstance(keys, dict) and key in keys]
        if homes:
            sug = f"; did you mean '{homes[0]}.{key}'?"
    return err(field, f"unknown key; known keys in [{table}]: {', '.join(known)}{sug}")


def _validate(kind: str, data: dict, base: dict) -> dict:
    """Check ``data`` (merged, overridden) against the layout of ``base`` and the
    optional effect keys; return the canonical resolved dict."""
    optional = _optional_keys(kind, base)
    tables = list(base) + [t for t in optional if t not in base]   # canonical table order
    for t, v in data.items():
        if t == "refine" and t not in tables:
            refinable = ", ".join(k for k in KINDS if get_case(k).refinable)
            raise err("refine", f"kind {kind!r} does not build its particles on one lattice, so "
                                f"it takes no refinement zones; kinds that do: {refinable}")
        if t not in tables:
            kind_note = f" for kind {kind!r}" if any(t in _raw_builtin(k)[0] for k in KINDS) else ""
            if not isinstance(v, dict):
                homes = [bt for bt, keys in base.items()
                         if bt != "phases" and isinstance(keys, dict) and t in keys]
                hint = f"; did you mean '{homes[0]}.{t}'?" if homes else suggest(t, tables)
                raise err(t, f"unknown top-level key{kind_note}; settings go in tables: "
                             f"{', '.join(sorted(tables))}{hint}")
            raise err(t, f"unknown table{kind_note}; known tables: {', '.join(sorted(tables))}"
                         f"{suggest(t, tables)}")
        if not isinstance(v, dict):
            raise err(t, f"must be a table ([{t}]), {got(v)}")

    out: dict = {}
    for t in tables:
        if t == "phases":
            out[t] = _validate_phases(kind, data.get(t, {}))
            continue
        given = data.get(t, {})
        layout = list(base.get(t, {})) + optional.get(t, [])
        for k in given:
            if k not in layout:
                raise _unknown_key(f"{t}.{k}", k, t, layout, base, kind)
        tab = {}
        for k in layout:
            field = f"{t}.{k}"
            if k not in base.get(t, {}) and k not in given:
                continue                     # optional effect key, not given
            value = given.get(k, base.get(t, {}).get(k))
            if field == "scene.kind":
                tab[k] = value  # checked already
                continue
            spec = _spec(kind, field) or SameTypeAs(base[t][k])
            if isinstance(spec, Choice) and spec.deferred:
                tab[k] = spec.check(field, value, full=False)
            else:
                tab[k] = spec.check(field, value)
        if tab or t in base:
            out[t] = tab

    _cross_checks(kind, out)
    # Canonical phase order: phases in use (phase-id order), then the rest sorted.
    in_use = get_case(kind).phases(out)
    ordered = {n: out["phases"][n] for n in in_use if n in out["phases"]}
    for n in sorted(out["phases"]):
        ordered.setdefault(n, out["phases"][n])
    out["phases"] = ordered
    return out


#: Usable range of the EOS stiffness K (Pa): far wider than any real fluid
#: (air 1e5, water 3e8), narrow enough that p, c and K-based time steps stay
#: finite, normal floating-point numbers.
_K_MIN, _K_MAX = 1e-100, 1e100


def _stiffness(phase: dict) -> float:
    try:
        return phase["rho0"] * phase["c0"] ** 2 / phase["gamma"]
    except OverflowError:
        return float("inf")


def _validate_phases(kind: str, phases: Any) -> dict:
    fixed = get_case(kind).fixed_phases
    if not isinstance(phases, dict):
        raise err("phases", f"must be a table of phase tables such as [phases.gas], {got(phases)}")
    out = {}
    for name, tab in phases.items():
        field = f"phases.{name}"
        if not _PHASE_NAME_RE.match(name):
            raise err(field, "phase names must start with a letter and use only letters, digits and _")
        if not isinstance(tab, dict):
            raise err(field, f"must be a table ([{field}]) with rho0, c0 and gamma, {got(tab)}")
        if fixed and name not in fixed:
            raise err(field, f"unknown phase for {kind}, which uses exactly the phases "
                             f"{' and '.join(repr(p) for p in fixed)}; remove or rename [{field}]"
                             f"{suggest(name, fixed)}")
        for k in tab:
            if k not in _PHASE_SPECS:
                raise err(f"{field}.{k}", f"unknown key; known keys in [{field}]: "
                                          f"{', '.join(sorted(_PHASE_SPECS))}{suggest(k, _PHASE_SPECS)}")
        res = {}
        for k in _PHASE_KEYS:
            if k in tab:
                res[k] = _PHASE_SPECS[k].check(f"{field}.{k}", tab[k])
            elif k == "eos":
                res[k] = default_eos(name)
            elif k in _PHASE_REQUIRED:
                raise err(f"{field}.{k}", f"missing; give {_PHASE_MISSING_HINT[k]} in [{field}]")
        for k, why in _LIQUID_ONLY.items():
            if k in res and res["eos"] != "tait":
                raise err(f"{field}.{k}", f'only for a liquid (eos = "tait"; this phase is '
                                          f'"{res["eos"]}", {why}): remove it')
        if "p_ref" in res and res["eos"] != "tait":
            raise err(f"{field}.p_ref", f'only allowed for eos = "tait" (this phase is '
                                        f'"{res["eos"]}"); remove p_ref or set eos = "tait"')
        # the EOS stiffness K = rho0 c0^2 / gamma (docs/METHOD.md §1) must be a
        # usable positive number (a gas's K is its p0)
        k = _stiffness(res)
        if not (_K_MIN <= k <= _K_MAX):
            key = "c0" if not 1e-50 <= res["c0"] <= 1e50 else "rho0"
            raise err(f"{field}.{key}", f"gives K = rho0 c0^2 / gamma = {k:.3g} Pa, outside "
                                        f"[{_K_MIN:g}, {_K_MAX:g}] Pa; check c0 and rho0 "
                                        "(SI units: m/s, kg/m^3)")
        out[name] = res
    for name in fixed:
        if name not in out:
            raise err(f"phases.{name}", f"missing; {kind} needs the phases "
                                        f"{' and '.join(repr(p) for p in fixed)}: add "
                                        f"[phases.{name}] with rho0, c0 and gamma")
    if not out:
        raise err("phases", "no phases defined; add tables such as [phases.water] with rho0, c0 and gamma")
    if any(res["eos"] == "perfect_gas" for res in out.values()):
        for name, res in out.items():
            if res.get("p_ref") == 0.0:
                raise err(f"phases.{name}.p_ref", "0 (gauge pressure) is for a liquid without "
                                                  "gas; with a gas phase give an absolute rest "
                                                  "pressure, or omit p_ref (the gas p0)")
    return out


def _cross_checks(kind: str, d: dict) -> None:
    """The kind's own checks (Case.check), then the generic ones: enough
    particles per segment, integrator and CFL within the measured limit."""
    from sphimpact.cases.base import MIN_PARTICLES_PER_SEGMENT
    case = get_case(kind)
    num = d["numerics"]
    segments = case.check(d)
    if segments:
        seg_name, seg = min(segments, key=lambda s: s[1])
        limit = seg / MIN_PARTICLES_PER_SEGMENT
        if num["dx"] > limit * (1 + 1e-12):
            raise err("numerics.dx", f"too coarse: need at least {MIN_PARTICLES_PER_SEGMENT} "
                                     f"particles in the smallest segment ({seg_name} = {seg:.6g} m), "
                                     f"so dx <= {limit:.10g} m (got {num['dx']!r})")

    check_refine(d, case.dim, kind)
    for eff in EFFECTS:
        if eff.check is not None:
            eff.check(case, d)

    _SPECS["numerics.integrator"].check("numerics.integrator", num["integrator"])
    table = integrators()[num["integrator"]]
    cfl = num["cfl"]
    dim = case.dim
    muscl = muscl_on(d)   # as the engine will run it
    cmax = table.cfl_limit(dim, muscl)
    if not (0 < cfl <= cmax):
        where = (" in 1D" if dim == 1 else f" in {dim}D") + (
            "" if muscl else " without MUSCL") + " (measured stability limit)"
        default = table.cfl_default if dim == 1 else _raw_builtin(kind)[0]["numerics"]["cfl"]
        raise err("numerics.cfl", f"must be in (0, {cmax!r}] for integrator "
                                  f"'{table.name}'{where} (got {cfl!r}); the default is "
                                  f"{default!r}")
