"""Campaigns: a calculation matrix as a data file, expanded into runs.

A campaign TOML file holds a base scene, defaults, explicit cases with
parameter overrides, optional generated axes (resolution, scheme options) and
optional Froude scaling that derives Partial / Complete Froude Scaling cases
from the scale-1 ones (docs/METHOD.md §4, theory.froude_factors):

    [campaign]  name, description, base (built-in scene or path)
    [defaults]  dotted scene keys applied to every case
    [[case]]    name, set = {dotted key = value}, expect = {quantity = printed value}
    [[axis]]    key = "numerics.dx", values = [...]       (each case x each value)
    [scaling]   ratio = 40, laws = ["pfs", "cfs"], names = {pfs = "PFS{index}"}
    [scaling.expect.<derived name>]  printed values of a derived case

Printed values (``expect``) are checked against the tool's own computation
to the printed digits (half a unit of the last printed decimal; give the
value as a string to keep trailing zeros, e.g. "0.0010"): a campaign whose
table disagrees with its own parameters is refused.

Every run gets a content-hash id: sha256 of the resolved scene and the code
version, so a run is stored once and a sweep can resume.
"""
from __future__ import annotations

import hashlib
import itertools
import math
import re
import tomllib
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path

from sphimpact import __version__
from sphimpact.errors import InputError
from sphimpact.config.scene import DEFAULT_SCENE, Scene, load_scene
from sphimpact.theory import SCALING_LAWS, froude_factors

CAMPAIGN_KEYS = {"campaign", "defaults", "case", "axis", "scaling"}
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")
CASE_KEYS = {"name", "set", "expect"}
SCALING_KEYS = {"ratio", "laws", "names", "expect", "cases"}
AXIS_KEYS = {"key", "values", "label"}


@dataclass
class Run:
    """One expanded case of a campaign: a resolved scene and its identity."""
    name: str
    scene: Scene
    base_case: str                  # the scale-1 case it derives from
    law: str = "none"               # "none", "pfs" or "cfs"
    axes: dict = field(default_factory=dict)
    printed: dict = field(default_factory=dict)   # the campaign's printed values (checked)

    @property
    def run_id(self) -> str:
        return run_id(self.scene)

    def parameters(self) -> dict:
        """The row of the calculation matrix (what --dry-run prints)."""
        return {"case": self.name, "base_case": self.base_case, "law": self.law,
                "scale": self.scene.get("scene.scale"), **scene_quantities(self.scene),
                **{f"axis_{k}": v for k, v in self.axes.items()},
                **{f"printed_{k}": v for k, v in self.printed.items()},
                "run_id": self.run_id}


def run_id(scene: Scene) -> str:
    """Content hash of the resolved scene and the code version."""
    text = scene.to_toml() + "\nsphimpact " + __version__ + "\n"
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def scene_quantities(scene: Scene) -> dict:
    """Derived quantities of a scene used in tables and expect checks (its case's)."""
    return scene.case.quantities(scene)


#: Generic Froude-scaled keys (docs/METHOD.md §4); every geometry.* key is a
#: length, and a case adds its own (Case.scaled_keys).
_GENERIC_SCALED = {"numerics.dx": "length", "numerics.t_end": "time",
                   "output.snapshot_every": "time",
                   # a moving wall (physics/wall_motion.py): its law scales as the flow
                   "wall_motion.velocity": "velocity", "wall_motion.ramp_time": "time",
                   "wall_motion.amplitude": "length", "wall_motion.period": "time",
                   "wall_motion.start": "time", "wall_motion.times": "time",
                   "wall_motion.displacements": "length",
                   # elastic structures (physics/structure.py, wall_panel.py): lengths,
                   # and E as a pressure (/lambda under CFS: the Cauchy number
                   # E / (rho g L) kept; unscaled under PFS, the same material)
                   "structure.thickness": "length", "structure.youngs_modulus": "pressure",
                   "panel.bottom": "length", "panel.top": "length",
                   "panel.thickness": "length", "panel.youngs_modulus": "pressure",
                   "panel.back_pressure": "pressure",
                   # refinement zones (config/refine.py): spacings and box corners
                   **{f"refine.{k}": "length" for k in ("dx", "x_lo", "x_hi", "y_lo", "y_hi",
                                                        "z_lo", "z_hi")},
                   "refine.background_pressure": "pressure"}


def _quantity_of(scene: Scene, path: tuple) -> str | None:
    """Which kind of quantity a scene key is, for Froude scaling (None: unscaled)."""
    dotted = ".".join(path)
    if dotted in scene.case.scaled_keys:
        return scene.case.scaled_keys[dotted]
    if path[0] == "geometry":
        return "length"
    if dotted in _GENERIC_SCALED:
        return _GENERIC_SCALED[dotted]
    if path[0] == "phases" and path[-1] == "c0":
        return "sound_speed"
    if path[0] == "phases" and path[-1] in ("p_ref", "p_cavitation"):
        return "pressure"
    return None


def froude_scaled(scene: Scene, ratio: float, law: str, name: str) -> Scene:
    """The model-scale scene (1/ratio) of a full-scale scene under a law."""
    f = froude_factors(ratio, law)
    data = scene.to_dict()

    def walk(node, path):
        for k, v in node.items():
            p = path + (k,)
            if isinstance(v, dict):
                walk(v, p)
            elif isinstance(v, float) and not isinstance(v, bool):
                q = _quantity_of(scene, p)
                if q is not None:
                    node[k] = v * f[q]
            elif isinstance(v, list) and all(isinstance(e, float) for e in v):
                q = _quantity_of(scene, p)      # a table column (wall_motion.times)
                if q is not None:
                    node[k] = [e * f[q] for e in v]

    walk(data, ())
    data["scene"]["scale"] = scene.get("scene.scale") / ratio
    data["scene"]["scaling_law"] = law
    data["scene"]["name"] = name
    return load_scene(data)


def _printed_tolerance(printed) -> float:
    """Half a unit of the last printed decimal."""
    text = printed if isinstance(printed, str) else repr(float(printed))
    exp = Decimal(text.strip()).as_tuple().exponent
    return 0.5 * 10.0 ** exp


def check_expect(run: Run, expect: dict, field_prefix: str) -> None:
    if not isinstance(expect, dict):
        raise InputError(field_prefix, "must be a table of quantity = printed value, "
                                       "e.g. expect = { impact_number = \"1.01\" }")
    quantities = scene_quantities(run.scene)
    run.printed.update(expect)
    for key, printed in expect.items():
        if key in quantities:
            value = quantities[key]
        else:
            try:
                value = run.scene.get(key)
            except KeyError:
                raise InputError(f"{field_prefix}.{key}",
                                 "unknown quantity; use one of "
                                 f"{', '.join(sorted(quantities))} or a dotted scene key") from None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{field_prefix}.{key}",
                             f"is not a number in case {run.name} ({value!r}); a printed value "
                             "can only be checked against a number") from None
        try:
            target = float(printed)
        except (TypeError, ValueError):
            raise InputError(f"{field_prefix}.{key}", f"expected a number, got {printed!r}") from None
        tol = _printed_tolerance(printed)
        if not math.isfinite(value) or abs(value - target) > tol * (1 + 1e-9):
            raise InputError(f"{field_prefix}.{key}",
                             f"the campaign prints {printed} but case {run.name} gives "
                             f"{value:.6g} (tolerance {tol:g}); fix the case or the printed value")


@dataclass
class Campaign:
    name: str
    description: str
    path: Path | None
    runs: list


def _table(doc: dict, key: str, field_name: str) -> dict:
    v = doc.get(key, {})
    if not isinstance(v, dict):
        raise InputError(field_name, "must be a table")
    return v


def _check_keys(table: dict, allowed: set, field_name: str) -> None:
    for k in table:
        if k not in allowed:
            raise InputError(f"{field_name}.{k}",
                             f"unknown key; known keys: {', '.join(sorted(allowed))}")


def load_campaign(path) -> Campaign:
    """Read, expand and check a campaign file (InputError on bad input)."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(str(path), "campaign file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(str(path), f"cannot read the campaign file ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(str(path), f"invalid TOML: {exc}") from None
    return expand(doc, path)


def expand(doc: dict, path: Path | None = None) -> Campaign:
    """Expand a parsed campaign document into its runs."""
    _check_keys(doc, CAMPAIGN_KEYS, "campaign file")
    head = _table(doc, "campaign", "campaign")
    _check_keys(head, {"name", "description", "base"}, "campaign")
    name = head.get("name", path.stem if path else "campaign")
    if not isinstance(name, str) or not name:
        raise InputError("campaign.name", "must be a non-empty string (it names the sweep directory)")
    if not _NAME_RE.match(name):   # it names a directory under sweeps/: no path in it
        raise InputError("campaign.name", f"must be a file-name-safe word (letters, digits, "
                                          f"_ . + -, starting with a letter or digit), got "
                                          f"{name!r}; it names the sweep directory sweeps/<name>")
    if not isinstance(head.get("description", ""), str):
        raise InputError("campaign.description", "must be a string")
    base = head.get("base", DEFAULT_SCENE)
    if path is not None and (path.parent / str(base)).is_file():
        base = str(path.parent / base)
    defaults = _table(doc, "defaults", "defaults")
    cases = doc.get("case", [])
    if not isinstance(cases, list) or not cases:
        raise InputError("case", "a campaign needs at least one [[case]] with a name")
    axes = doc.get("axis", [])
    if not isinstance(axes, list):
        raise InputError("axis", "must be an array of tables [[axis]]")
    for k, ax in enumerate(axes):
        if not isinstance(ax, dict):
            raise InputError(f"axis[{k}]", "must be a table: [[axis]] key = \"numerics.dx\", values = [...]")
        _check_keys(ax, AXIS_KEYS, f"axis[{k}]")
        if "key" not in ax or not isinstance(ax.get("values"), list) or not ax["values"]:
            raise InputError(f"axis[{k}]", "needs key = \"dotted.scene.key\" and a non-empty values list")

    base_runs = []
    seen = set()
    for k, case in enumerate(cases):
        field_name = f"case[{k}]"
        if not isinstance(case, dict):
            raise InputError(field_name, "must be a table")
        _check_keys(case, CASE_KEYS, field_name)
        cname = case.get("name")
        if not isinstance(cname, str) or not cname:
            raise InputError(f"{field_name}.name", "every case needs a name")
        overrides = dict(defaults)
        sets = case.get("set", {})
        if not isinstance(sets, dict):
            raise InputError(f"{field_name}.set", "must be a table of dotted scene keys")
        overrides.update(sets)
        overrides["scene.name"] = cname
        try:
            scene = load_scene(base, overrides)
        except InputError as exc:
            raise InputError(f"{field_name} ({cname}): {exc.field}", exc.message) from None
        expect = case.get("expect", {})
        for combo in itertools.product(*[ax["values"] for ax in axes]):
            if not axes:
                variant = Run(cname, scene, cname)
            else:
                labels = {ax.get("label", ax["key"].split(".")[-1]): v for ax, v in zip(axes, combo)}
                vname = cname + "".join(f"_{lab}{val:g}" if isinstance(val, float) else f"_{lab}{val}"
                                        for lab, val in labels.items())
                ov = dict(overrides)
                ov.update({ax["key"]: v for ax, v in zip(axes, combo)})
                ov["scene.name"] = vname
                try:
                    vscene = load_scene(base, ov)
                except InputError as exc:
                    raise InputError(f"axis ({vname}): {exc.field}", exc.message) from None
                variant = Run(vname, vscene, cname, axes=labels)
            if variant.name in seen:
                raise InputError(f"{field_name}.name", f"duplicate case name {variant.name!r}")
            seen.add(variant.name)
            # the printed values must hold for every variant the case expands into
            check_expect(variant, expect, f"{field_name}.expect")
            base_runs.append((k, variant))

    runs = [r for _, r in base_runs]
    scaling = _table(doc, "scaling", "scaling")
    if scaling:
        _check_keys(scaling, SCALING_KEYS, "scaling")
        ratio = scaling.get("ratio")
        if (isinstance(ratio, bool) or not isinstance(ratio, (int, float))
                or not math.isfinite(ratio) or not ratio > 1):
            raise InputError("scaling.ratio", "must be a number > 1 (model length = full length / ratio)")
        laws = scaling.get("laws", list(SCALING_LAWS))
        if not isinstance(laws, list) or not laws:
            raise InputError("scaling.laws", "must be a list of laws, e.g. laws = [\"pfs\", \"cfs\"]")
        for law in laws:
            if law not in SCALING_LAWS:
                raise InputError("scaling.laws", f"unknown law {law!r}; use {', '.join(SCALING_LAWS)}")
        names = scaling.get("names", {})
        if not isinstance(names, dict):
            raise InputError("scaling.names", "must be a table of law = \"name pattern\", "
                                              "e.g. names = { cfs = \"CFS{index}\" }")
        for law, pattern in names.items():
            if law not in SCALING_LAWS:
                raise InputError(f"scaling.names.{law}", f"unknown law; use {', '.join(SCALING_LAWS)}")
            try:
                if not isinstance(pattern, str) or not pattern.format(index=1, name="R1", law=law):
                    raise ValueError
            except (KeyError, IndexError, ValueError, AttributeError):
                raise InputError(f"scaling.names.{law}",
                                 f"bad name pattern {pattern!r}; use a string with the "
                                 "placeholders {index}, {name} and {law}") from None
        expects = scaling.get("expect", {})
        if not isinstance(expects, dict):
            raise InputError("scaling.expect", "must be a table of [scaling.expect.<derived name>] tables")
        for dname, table in expects.items():
            if not isinstance(table, dict):
                raise InputError(f"scaling.expect.{dname}", "must be a table of quantity = printed value")
        only = scaling.get("cases")
        case_names = [c.get("name") for c in cases]
        if only is not None:
            if not isinstance(only, list) or not only or not all(isinstance(c, str) for c in only):
                raise InputError("scaling.cases", "must be a non-empty list of case names, "
                                                  "e.g. cases = [\"R1\"]")
            for c in only:
                if c not in case_names:
                    raise InputError("scaling.cases", f"no [[case]] named {c!r}; cases: "
                                                      f"{', '.join(map(str, case_names))}")
        derived = set()
        for law in laws:
            for k, run in base_runs:
                if only is not None and run.base_case not in only:
                    continue
                pattern = names.get(law, "{name}_" + law)
                suffix = run.name[len(run.base_case):]
                dname = pattern.format(index=k + 1, name=run.base_case, law=law) + suffix
                if dname in seen:
                    raise InputError("scaling.names", f"derived case name {dname!r} clashes")
                seen.add(dname)
                derived.add(dname)
                scene = froude_scaled(run.scene, float(ratio), law, dname)
                runs.append(Run(dname, scene, run.base_case, law, dict(run.axes)))
        for dname in expects:
            if dname not in derived:
                raise InputError(f"scaling.expect.{dname}", "names no derived case"
                                 + ("; a scale-1 case's printed values go in its [[case]] expect"
                                    if dname in seen else ""))
        for run in runs:
            if run.name in expects:
                check_expect(run, expects[run.name], f"scaling.expect.{run.name}")
    return Campaign(name, head.get("description", ""), path, runs)
