"""Validation in one place: gearcad.design.check_section checks every input field's type (coerce_value), range and
choices where the design is made, for a design read from a file and one made in Python alike; the configuration
reader checks only the section and key names."""

from __future__ import annotations

import typing
from dataclasses import dataclass

import pytest

from gearcad.config import coerce_value, design_from_dict, section_types
from gearcad.design import (
    DriveDesign,
    DriveInputs,
    HobInputs,
    MaterialInputs,
    MaterialsTable,
    check_section,
    param,
)
from gearcad.errors import DesignError
from gearcad.explore.spec import parse_sweep

Tint = str  # a type whose *name* contains "int": the annotation string is "Tint", the type is str


@dataclass(frozen=True)
class PaintInputs:
    """A section the way the input sections are written (``from __future__ import annotations``: string types)."""

    tint: Tint = param("red", "-", "a colour name", choices=("red", "blue"))
    coats: int = param(2, "-", "coats", minimum=1)


def test_a_type_named_like_int_is_not_taken_for_int():
    """``"int" in str(f.type)`` took "Tint" (a str) for a whole number; the resolved annotation does not."""
    assert str(PaintInputs.__dataclass_fields__["tint"].type) == "Tint"  # the string the substring match read
    check_section("paint", PaintInputs(tint="blue"))  # used to raise "must be a whole number, got 'blue'"
    hints = typing.get_type_hints(PaintInputs)
    assert coerce_value("paint.tint", "blue", hints["tint"]) == "blue"
    with pytest.raises(DesignError, match="must be a string") as err:
        coerce_value("paint.tint", 3, hints["tint"])
    assert err.value.keys == ("paint.tint",)
    # the halves still do their jobs on the same section: a choice, a bound, a type
    with pytest.raises(DesignError, match=r"must be one of 'red', 'blue', got 'green'"):
        check_section("paint", PaintInputs(tint="green"))
    with pytest.raises(DesignError, match=r"must be >= 1 -, got 0"):
        check_section("paint", PaintInputs(coats=0))
    with pytest.raises(DesignError, match="must be a whole number"):
        coerce_value("paint.coats", 2.5, hints["coats"])


WRONG_TYPES = [
    ("drive", "flexspline_teeth", 160.0, "must be a whole number"),
    ("drive", "flexspline_teeth", True, "must be a whole number"),
    ("drive", "module", True, "must be a number"),
    ("drive", "module", float("inf"), "must be finite"),
    ("drive", "module", "0.5", "must be a number"),
    ("hob", "tip_center", [0.5, "x"], "must be a number"),
    ("hob", "tip_center", 0.5, "must be a list"),
    ("rigid", "flank_allowance", True, "must be a number or a string"),
    ("export", "step_colors", 1, "must be true or false"),
    ("flexspline", "type", 1, "must be a string"),
]


@pytest.mark.parametrize("section, key, value, words", WRONG_TYPES)
def test_a_wrong_type_names_the_key(section, key, value, words):
    assert key in typing.get_type_hints(section_types()[section])
    with pytest.raises(DesignError, match=words) as err:
        design_from_dict({section: {key: value}})
    assert err.value.keys[0].startswith(f"{section}.{key}")


@pytest.mark.parametrize("section, key, value, words", [
    ("drive", "module", 0.0, "must be > 0.0 mm, got 0.0"),
    ("drive", "flexspline_teeth", 3000, "must be <= 2000 -"),
    ("rigid", "flank_allowance", "manual", "must be a number or one of 'auto', got 'manual'"),
    ("rigid", "flank_allowance", 0.5, "must be <= 0.2 m"),
    ("flexspline", "type", "bowl", "must be one of 'cup', 'hat'"),
])
def test_a_value_out_of_range_names_the_key(section, key, value, words):
    with pytest.raises(DesignError, match=words) as err:
        design_from_dict({section: {key: value}})
    assert err.value.keys == (f"{section}.{key}",)


def test_a_user_material_is_checked_like_a_section():
    base = {"youngs_modulus": 200e3, "poisson_ratio": 0.3, "ultimate": 900.0, "yield_strength": 700.0,
            "endurance": 400.0, "endurance_cycles": 1e7, "contact_allowable": 1200.0, "density": 7850.0}
    design_from_dict({"materials": {"mine": base}})
    with pytest.raises(DesignError, match="must be a number") as err:
        design_from_dict({"materials": {"mine": {**base, "density": "heavy"}}})
    assert err.value.keys == ("materials.mine.density",)
    with pytest.raises(DesignError, match="must be > 0.0") as err:
        design_from_dict({"materials": {"mine": {**base, "density": -1.0}}})
    assert err.value.keys == ("materials.mine.density",)


@pytest.mark.parametrize("sample, key", [
    ({"method": "lhs", "points": 2.5}, "sample.points"),
    ({"method": "lhs", "points": True}, "sample.points"),
    ({"method": "grid", "seed": "7"}, "sample.seed"),
])
def test_the_sweep_file_is_typed_by_the_same_check(tmp_path, sample, key):
    (tmp_path / "base.toml").write_text("[drive]\nmodule = 1.0\nflexspline_teeth = 80\nrigid_teeth = 82\n")
    axis = {"key": "hob.pressure_angle", "values": [18.0, 20.0]} if sample["method"] == "grid" else \
        {"key": "hob.pressure_angle", "min": 18.0, "max": 22.0}
    with pytest.raises(DesignError, match="must be a whole number") as err:
        parse_sweep({"base": "base.toml", "sample": sample, "axis": [axis]}, tmp_path)
    assert err.value.keys == (key,)


@pytest.mark.parametrize("section, key, value, words", WRONG_TYPES)
def test_a_design_made_in_python_is_type_checked_like_a_file(section, key, value, words):
    """``DriveDesign(drive=DriveInputs(module="0.5"))`` was accepted (and 160.5 teeth); now the same DesignError as
    the file's, naming the key."""
    with pytest.raises(DesignError, match=words) as made:
        DriveDesign(**{section: section_types()[section](**{key: value})})
    with pytest.raises(DesignError) as read:
        design_from_dict({section: {key: value}})
    assert made.value.keys == read.value.keys and made.value.keys[0].startswith(f"{section}.{key}")
    assert str(made.value) == str(read.value)


def test_a_whole_number_for_a_float_is_stored_as_a_float():
    made = DriveDesign(drive=DriveInputs(module=1, flexspline_teeth=100, rigid_teeth=102))
    assert type(made.drive.module) is float and made.drive.module == 1.0
    assert made == design_from_dict({"drive": {"module": 1.0, "flexspline_teeth": 100, "rigid_teeth": 102}})


def test_a_section_of_the_wrong_class_names_the_section():
    with pytest.raises(DesignError, match="must be a DriveInputs") as err:
        DriveDesign(drive=HobInputs())  # type: ignore[arg-type]
    assert err.value.keys == ("drive",)


def test_a_user_material_made_in_python_is_type_checked():
    good = {"youngs_modulus": 2e5, "poisson_ratio": 0.3, "ultimate": 900.0, "yield_strength": 700.0,
            "endurance": 400.0, "endurance_cycles": 1e7, "contact_allowable": 1500.0, "density": 7850.0}
    MaterialsTable((("mine", MaterialInputs(**good)),))
    with pytest.raises(DesignError, match="must be a number") as err:
        MaterialsTable((("mine", MaterialInputs(**{**good, "density": "heavy"})),))
    assert err.value.keys == ("materials.mine.density",)
