"""TOML configuration <-> :class:`~gearcad.design.DriveDesign`, templates and the key reference.

A configuration file has one table per input section (``[drive]``,
``[hob]``, ...) and an optional ``[meta]`` table (``name``,
``description``). Every key is checked: unknown keys, wrong types and
non-finite numbers are errors that name the key, so a typo never passes
silently.
"""

from __future__ import annotations

import sys
import tomllib
import typing
from dataclasses import MISSING, fields
from importlib import resources
from pathlib import Path
from typing import Any

from gearcad.design import DriveDesign, MaterialInputs, MaterialsTable, accepts_number, coerce_value
from gearcad.errors import DesignError

__all__ = ["META_KEYS", "coerce_value", "config_reference", "design_from_dict", "load_config", "section_types",
           "template_names", "template_path"]

# keys of earlier versions that now live elsewhere: the error says where
MOVED_KEYS = {"tolerance.print_oversize_mean": "print.oversize"}

META_KEYS = {"name": "short name of the design (default: the file name)",
             "description": "one line shown by `gearcad templates`"}


def section_types() -> dict[str, type]:
    """Configuration section name -> input dataclass, in file order."""
    hints = typing.get_type_hints(DriveDesign)
    return {f.name: hints[f.name] for f in fields(DriveDesign)}


def design_from_dict(data: dict[str, Any]) -> DriveDesign:
    """Build and validate a design from a parsed configuration."""
    sections = section_types()
    unknown = [k for k in data if k not in sections and k != "meta"]
    if unknown:
        raise DesignError(unknown[0], f"unknown section; allowed: {', '.join(['meta', *sections])}")
    meta = data.get("meta", {})
    if not isinstance(meta, dict):
        raise DesignError("meta", "must be a table")
    for k, v in meta.items():
        if k not in META_KEYS:
            raise DesignError(f"meta.{k}", f"unknown key; allowed: {', '.join(META_KEYS)}")
        if not isinstance(v, str):
            raise DesignError(f"meta.{k}", "must be a string")
    built: dict[str, Any] = {}
    for name, cls in sections.items():
        table = data.get(name, {})
        if not isinstance(table, dict):
            raise DesignError(name, "must be a table of keys")
        if cls is MaterialsTable:
            built[name] = _materials_from_dict(table)
            continue
        known = {f.name for f in fields(cls)}
        for k in table:
            if f"{name}.{k}" in MOVED_KEYS:
                raise DesignError(f"{name}.{k}", f"moved to {MOVED_KEYS[f'{name}.{k}']}")
            if k not in known:
                raise DesignError(f"{name}.{k}", f"unknown key; allowed: {', '.join(sorted(known))}")
        built[name] = cls(**table)
    return DriveDesign(**built)  # types, ranges, choices: design.check_section, as for a design made in Python


def _materials_from_dict(table: dict[str, Any]) -> MaterialsTable:
    """``[materials.NAME]`` tables -> user materials, every key checked like a section's."""
    known = {f.name for f in fields(MaterialInputs)}
    entries = []
    for name, entry in table.items():
        if not isinstance(entry, dict):
            raise DesignError(f"materials.{name}", "must be a table of material keys, e.g. [materials.my_steel]")
        for k in entry:
            if k not in known:
                raise DesignError(f"materials.{name}.{k}", f"unknown key; allowed: {', '.join(sorted(known))}")
        missing = [f.name for f in fields(MaterialInputs) if f.default is MISSING and f.name not in entry]
        if missing:
            raise DesignError(tuple(f"materials.{name}.{k}" for k in missing), "required for a user material")
        entries.append((name, MaterialInputs(**entry)))
    return MaterialsTable(tuple(entries))


def read_toml(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise DesignError("config", f"no such file: {path}")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise DesignError("config", f"{path}: not valid TOML ({exc})") from None
    except UnicodeDecodeError:
        raise DesignError("config", f"{path}: not a UTF-8 text file") from None


def load_config(path: str | Path) -> tuple[DriveDesign, dict[str, str]]:
    """Read a TOML file; returns the design and its ``[meta]`` table (name defaults to the file stem)."""
    data = read_toml(path)
    design = design_from_dict(data)
    meta = {"name": Path(path).stem, "description": ""}
    meta.update(data.get("meta", {}))
    return design, meta


# ---------------------------------------------------------------------------
# Templates


def _template_dir() -> Path:
    here = Path(__file__).resolve().parent
    repo = here.parent / "templates"
    if repo.is_dir():
        return repo
    return Path(str(resources.files("gearcad") / "templates"))


def template_names() -> list[str]:
    return sorted(p.stem for p in _template_dir().glob("*.toml"))


def template_path(name: str) -> Path:
    path = _template_dir() / f"{name}.toml"
    if not path.is_file():
        raise DesignError("template", f"unknown template {name!r}; available: {', '.join(template_names())}")
    return path


# ---------------------------------------------------------------------------
# Reference documentation generated from the dataclasses


def _fmt_default(f) -> str:
    if f.default is not MISSING:
        if isinstance(f.default, bool):
            return "true" if f.default else "false"
        return "derived" if f.default is None else repr(f.default).replace("'", '"')
    if f.default_factory is not MISSING:
        v = f.default_factory()
        return repr(v)
    return "required"


def config_reference() -> str:
    """Markdown table of every configuration key: unit, default, meaning."""
    unit_names = {"m": "module", "mm": "mm", "deg": "degree", "-": "-"}  # others (MPa, N·m, rpm) as written
    lines = ["| key | unit | default | meaning |", "| --- | --- | --- | --- |"]
    for k, doc in META_KEYS.items():
        lines.append(f"| `meta.{k}` | - | - | {doc} |")
    for name, cls in section_types().items():
        if cls is MaterialsTable:
            name, cls = "materials.NAME", MaterialInputs
        hints = typing.get_type_hints(cls)
        for f in fields(cls):
            unit = unit_names.get(f.metadata.get("unit", "-"), f.metadata.get("unit", "-"))
            doc = f.metadata.get("doc", "")
            choices = f.metadata.get("choices")
            if choices:
                number = "a number or " if accepts_number(hints[f.name]) else ""
                doc += f" ({number}one of " + ", ".join(f"`{c}`" for c in choices) + ")"
            lines.append(f"| `{name}.{f.name}` | {unit} | {_fmt_default(f)} | {doc} |")
    return "\n".join(lines)


README_START = "<!-- config-reference:start -->"
README_END = "<!-- config-reference:end -->"


def update_readme(path: Path) -> bool:
    """Rewrite the configuration reference between the README markers; True if it changed."""
    text = path.read_text(encoding="utf-8")
    head, rest = text.split(README_START, 1)
    _, tail = rest.split(README_END, 1)
    new = f"{head}{README_START}\n{config_reference()}\n{README_END}{tail}"
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text


if __name__ == "__main__":  # python -m gearcad.config  -> refresh README.md's reference
    readme = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1] / "README.md"
    print("updated" if update_readme(readme) else "up to date", readme)
