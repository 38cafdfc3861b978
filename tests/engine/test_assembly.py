"""The engine is assembled from the effect registry (physics/effects.py,
engine/assembly.py): the compiled switch set, the work arrays and the
checks follow from the registry entries; an absent effect has no array and
its switch is off, so none of its code is compiled into the stepper."""
from __future__ import annotations

import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.assembly import Engine
from sphimpact.engine.state import Workspace
from sphimpact.engine.stepper import Switches, stepper, switches_tag
from sphimpact.errors import InputError
from sphimpact.physics.effects import EFFECTS, SWITCH_NAMES


def _engine(name, overrides=()):
    sc = load_scene(name, list(overrides))
    return Engine(sc, sc.case.build(sc))


@pytest.mark.parametrize("name, overrides", [
    ("gas_column_1d", ()),
    ("gas_column_1d", ("numerics.muscl=false", "numerics.shifting=true", "scene.gravity=0")),
    ("shock_tube_1d", ("right.phase=water", "geometry.walls=false")),
    ("falling_patch_2d", ("numerics.dx=0.25",)),
])
def test_switches_and_arrays_follow_the_registry(name, overrides):
    e = _engine(name, overrides)
    assert list(Switches._fields[:len(SWITCH_NAMES)]) == list(SWITCH_NAMES)
    for eff in EFFECTS:
        on = eff.name in e.effects
        if eff.switch:
            assert getattr(e.switches, eff.name) == int(on), eff.name
        else:       # a table effect (cavitation): no switch, its phase-table column
            assert eff.name not in Switches._fields
        for arr in eff.arrays:
            a = getattr(e.ws, arr.name)
            full = arr.shape(e.d, e.n, 2 if e.ws.tbuf.shape[0] else 1)
            assert a.ndim == len(full) and a.dtype == np.dtype(arr.dtype), arr.name
            if not on:
                assert a.size == 0, (eff.name, arr.name)      # an absent effect owns no memory
            else:
                assert a.shape == full, (eff.name, arr.name)
    assert set(Workspace._fields) >= {a.name for eff in EFFECTS for a in eff.arrays}


def test_effect_sets_compile_apart():
    """Each switch set is its own compiled stepper, under its own name."""
    a = _engine("gas_column_1d").switches
    b = a._replace(muscl=0, same_variant=2)
    assert switches_tag(a) != switches_tag(b)
    assert stepper(a) is stepper(a) and stepper(a) is not stepper(b)
    assert stepper(a).py_func.__qualname__ == switches_tag(a)
    assert all(name[0] + str(getattr(a, name)) in switches_tag(a) for name in SWITCH_NAMES)


def test_a_required_effect_cannot_be_disabled():
    sc = load_scene("shock_tube_1d", ["effects.disable=interface"])
    with pytest.raises(InputError) as exc:
        Engine(sc, sc.case.build(sc))
    assert exc.value.field == "effects.disable" and "two phases" in str(exc.value)


def test_walls_drop_out_without_wall_planes():
    e = _engine("shock_tube_1d", ["geometry.walls=false"])
    assert "walls" not in e.effects and e.switches.walls == 0


def test_effect_keys_are_optional_where_a_kind_does_not_list_them():
    """numerics.shifting_coefficient belongs to the shifting effect; the gas
    column's built-in scene does not list it: valid there, absent from the
    resolved scene (and its content hash) unless given, and the engine uses
    the registry default."""
    base = load_scene(None)
    assert "shifting_coefficient" not in base.data["numerics"]
    given = load_scene(None, ["numerics.shifting_coefficient=3", "numerics.shifting=true"])
    assert given.data["numerics"]["shifting_coefficient"] == 3.0
    assert given.content_hash() != load_scene(None, ["numerics.shifting=true"]).content_hash()
    default = load_scene(None, ["numerics.shifting=true"])
    assert Engine(default, default.case.build(default)).shift == 2.0
    assert Engine(given, given.case.build(given)).shift == 3.0
    with pytest.raises(InputError, match="numerics.shifting_coefficient"):
        load_scene(None, ["numerics.shifting_coefficient=-1"])
