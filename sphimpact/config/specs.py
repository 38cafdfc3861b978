"""Key specifications: how one scene key is checked, and the one-line messages.

A spec checks and normalises the value of one dotted key (``numerics.dx``)
and raises :class:`~sphimpact.errors.InputError` naming the key, saying what
is wrong and how to fix it, on one line. The generic keys are specified in
``config/scene.py``, the keys of a scene kind in its case module
(``cases/<kind>.py``, attribute ``specs``), the keys of an effect in its
registry entry (``physics/effects.py``).

This module is light to import (standard library only).
"""
from __future__ import annotations

import difflib
import math
import re
from typing import Any, Callable, Iterable

from sphimpact.errors import InputError

__all__ = ["Spec", "Num", "Choice", "Bool", "Name", "PhaseRef", "NameList", "SameTypeAs",
           "positive", "LENGTH", "fmt", "got", "one_line", "err", "suggest", "rest_pressures"]

_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")


# --------------------------------------------------------------------------
# value descriptions used in messages
# --------------------------------------------------------------------------

def fmt(v: Any) -> str:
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


def got(v: Any) -> str:
    if isinstance(v, bool):
        return f"got {fmt(v)} (a boolean)"
    return f"got {fmt(v)}"


def one_line(text: str) -> str:
    return " ".join(str(text).split())


def err(field: str, message: str) -> InputError:
    return InputError(field, one_line(message))


def suggest(word: str, choices: Iterable[str]) -> str:
    m = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean '{m[0]}'?" if m else ""


# --------------------------------------------------------------------------
# per-key specifications
# --------------------------------------------------------------------------

class Spec:
    """Checks and normalises the value of one key."""

    def check(self, field: str, value: Any) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError


class Num(Spec):
    """A finite number in ``unit`` ("" = dimensionless), optionally in a range."""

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
            raise err(field, f"expected {self.expected()}, {got(value)}{hint}")
        value = float(value)
        if not math.isfinite(value):
            raise err(field, f"must be a finite number, {got(value)}")
        if self.ok is not None and not self.ok(value):
            raise err(field, f"{self.need} (got {fmt(value)})")
        return value


class Choice(Spec):
    """One of a set of names; ``choices`` may be a callable (looked up lazily).
    ``deferred`` choices are only type-checked in the per-table pass and
    checked in full at the end (config/scene.py, the cross-checks)."""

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
            raise err(field, f"expected a string, one of {opts}; {got(value)}")
        if full and value not in self.choices:
            opts = ", ".join(f'"{c}"' for c in self.choices)
            raise err(field, f"unknown {self.what} {fmt(value)}; choose one of {opts}"
                             f"{suggest(value, self.choices)}")
        return value


class Bool(Spec):
    def check(self, field, value):
        if not isinstance(value, bool):
            raise err(field, f"expected true or false (a TOML boolean, unquoted), {got(value)}")
        return value


class Name(Spec):
    """A scene name: used as the default output file name."""

    def check(self, field, value):
        if not isinstance(value, str):
            raise err(field, f'expected a string (quote it: name = "..."), {got(value)}')
        if not _NAME_RE.match(value):
            raise err(field, "must be a file-name-safe word (letters, digits, _ . + -, "
                             f"starting with a letter or digit), {got(value)}")
        return value


class PhaseRef(Spec):
    """Name of a phase; whether it exists is checked once [phases] is known."""

    def check(self, field, value):
        if not isinstance(value, str) or not value:
            raise err(field, f'expected the name of a table in [phases] (e.g. phase = "water"), '
                             f"{got(value)}")
        return value


class NameList(Spec):
    """A list of names from ``choices`` (a callable, looked up lazily), duplicates
    dropped: ``[effects] disable``."""

    def __init__(self, what: str, choices: Callable[[], Iterable[str]], example: str):
        self.what = what
        self._choices = choices
        self.example = example

    def check(self, field, value):
        names = tuple(self._choices())
        valid = ", ".join(names)
        if not isinstance(value, list):
            raise err(field, f"expected a list of {self.what} names (e.g. {self.example}), "
                             f"{got(value)}; valid names: {valid}")
        out = []
        for item in value:
            if not isinstance(item, str) or item not in names:
                sug = suggest(item, names) if isinstance(item, str) else ""
                raise err(field, f"unknown {self.what} {fmt(item)}; valid names: {valid}{sug}")
            if item not in out:
                out.append(item)
        return out


class NumList(Spec):
    """A list of finite numbers in ``unit`` (a table column: wall_motion.times)."""

    def __init__(self, unit: str):
        self.unit = unit

    def check(self, field, value):
        if not isinstance(value, (list, tuple)):
            raise err(field, f"expected a list of numbers in {self.unit} (e.g. [0.0, 0.1]), "
                             f"{got(value)}")
        num = Num(self.unit)
        return [num.check(f"{field}[{k}]", v) for k, v in enumerate(value)]


class WallRef(Spec):
    """Name of one of the scene's walls; which names exist is checked against
    the case (Case.wall_names) once the scene is resolved."""

    def check(self, field, value):
        if not isinstance(value, str) or not value:
            raise err(field, f'expected the name of a wall (e.g. wall = "bottom"), {got(value)}')
        return value


class SameTypeAs(Spec):
    """Fallback for a key present in a built-in scene without a spec."""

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
            raise err(field, f"expected a value like {fmt(d)}, {got(value)}")
        return value


def positive(what: str, unit: str) -> Num:
    return Num(unit, lambda v: v > 0, f"must be a positive {what} in {unit}")


LENGTH = positive("length", "m")


def rest_pressures(phases: dict, names: Iterable[str]) -> dict:
    """The rest pressure p_ref of each phase (docs/METHOD.md §1), phases given
    by their validated tables and ``names`` in phase-id order: K = rho0 c0^2 /
    gamma for a perfect gas; for a Tait liquid its p_ref if given, else the p0
    of the first gas phase (else 101325 Pa), so that the phases are at rest
    at one pressure."""
    names = list(names)
    gas_p0 = next((phases[n]["rho0"] * phases[n]["c0"] ** 2 / phases[n]["gamma"]
                   for n in names if phases[n]["eos"] == "perfect_gas"), None)
    out = {}
    for n in names:
        ph = phases[n]
        if ph["eos"] == "perfect_gas":
            out[n] = ph["rho0"] * ph["c0"] ** 2 / ph["gamma"]
        elif ph.get("p_ref") is not None:
            out[n] = ph["p_ref"]
        else:
            out[n] = gas_p0 if gas_p0 is not None else 101325.0
    return out
