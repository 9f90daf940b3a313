"""Command line: ``gearcad profiles|build|check|new|templates ...``.

Exit codes: 0 success, 2 bad input (the message names the key), 1 internal
failure (a bug or a failed check: the traceback is printed with
``GEARCAD_DEBUG=1``).
"""

from __future__ import annotations

import os
import sys
import traceback
from pathlib import Path

import click

from gearcad.errors import CheckError, DesignError

__all__ = ["main"]

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2


class Reporter:
    """Progress lines on stderr when it is a terminal; silent otherwise or with --quiet."""

    def __init__(self, quiet: bool):
        self.enabled = not quiet and sys.stderr.isatty()

    def __call__(self, message: str) -> None:
        if self.enabled:
            click.echo(f"  … {message}", err=True)


def _fail(exc: BaseException) -> None:
    if isinstance(exc, DesignError):
        click.echo(f"gearcad: error: {exc}", err=True)
        sys.exit(EXIT_BAD_INPUT)
    if isinstance(exc, CheckError):
        click.echo(f"gearcad: check failed: {exc}", err=True)
        sys.exit(EXIT_FAILURE)
    if os.environ.get("GEARCAD_DEBUG"):
        traceback.print_exception(exc)
    click.echo(f"gearcad: internal error: {type(exc).__name__}: {exc} (set GEARCAD_DEBUG=1 for the traceback)", err=True)
    sys.exit(EXIT_FAILURE)


def _default_out(meta: dict[str, str]) -> Path:
    return Path("outputs") / meta["name"]


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="gearcad")
def cli() -> None:
    """gearcad: harmonic drive gears with CTC double-circular-arc teeth.

    Configs are TOML files (see `gearcad templates`); results go to
    outputs/<name>/ unless --out is given.
    """


@cli.command()
@click.argument("config", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), help="output folder [outputs/<name>]")
@click.option("--force", is_flag=True, help="replace an output folder that holds other content")
@click.option("--quiet", "-q", is_flag=True, help="no progress messages")
def profiles(config: Path, out: Path | None, force: bool, quiet: bool) -> None:
    """2D profile chain only: CSV profiles, plots and report.json."""
    from gearcad.config import load_config
    from gearcad.pipeline import run_profiles

    try:
        design, meta = load_config(config)
        target = out or _default_out(meta)
        job = run_profiles(design, meta, target, force=force, progress=Reporter(quiet))
    except Exception as exc:  # noqa: BLE001 - mapped to exit codes
        _fail(exc)
    if not quiet:
        fit = job.report["rigid_fit"]
        click.echo(f"wrote {target}  (fit RMS {fit['rms_mm'] * 1000:.3f} µm, max {fit['max_mm'] * 1000:.3f} µm, "
                   f"cutter round trip {job.report['cutter']['roundtrip_max_mm']:.1e} mm)")


@cli.command()
@click.argument("config", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), help="output folder [outputs/<name>]")
@click.option("--force", is_flag=True, help="replace an output folder that holds other content")
@click.option("--quiet", "-q", is_flag=True, help="no progress messages")
@click.option("--strict", is_flag=True,
              help="exit 1 when the meshing analysis or the 3D check finds interference or no contact")
def build(config: Path, out: Path | None, force: bool, quiet: bool, strict: bool) -> None:
    """Profiles, meshing analysis, solids, STEP/STL/3MF/DXF exports and their checks.

    Interference or missing contact of the deformed flexspline with the rigid spline or the
    wave generator is a design verdict: the folder is written, the amounts are reported
    (stderr, report.json, report.html), and --strict turns it into exit code 1.
    """
    from gearcad.config import load_config
    from gearcad.pipeline import run_build

    try:
        design, meta = load_config(config)
        target = out or _default_out(meta)
        job = run_build(design, meta, target, force=force, progress=Reporter(quiet))
    except Exception as exc:  # noqa: BLE001 - mapped to exit codes
        _fail(exc)
    warnings = job.design_warnings()
    for w in warnings:
        click.echo(f"gearcad: warning: {w}", err=True)
    if not quiet:
        parts = job.report["parts"]
        vols = ", ".join(f"{k} {v['volume_mm3'] / 1000:.1f} cm3" for k, v in parts.items())
        verdict = "see the warnings above" if warnings else "no interference, in contact"
        click.echo(f"wrote {target}  ({vols}; all part checks passed; {verdict})")
    if warnings and strict:
        sys.exit(EXIT_FAILURE)


@cli.command()
@click.argument("folder", type=click.Path(file_okay=False, path_type=Path))
@click.option("--quiet", "-q", is_flag=True, help="no summary line")
def check(folder: Path, quiet: bool) -> None:
    """Re-verify a `gearcad build` folder: files, STEP re-import, meshes, tooth counts."""
    from gearcad.pipeline import verify_folder

    try:
        verify_folder(folder)
    except Exception as exc:  # noqa: BLE001
        _fail(exc)
    if not quiet:
        click.echo(f"{folder}: all checks passed")


@cli.command()
@click.argument("name")
@click.option("--from", "template", default="default", show_default=True, help="template to start from")
@click.option("--force", is_flag=True, help="overwrite an existing file")
def new(name: str, template: str, force: bool) -> None:
    """Write a starter config NAME.toml from a template."""
    from gearcad.config import template_path

    try:
        src = template_path(template)
        dest = Path(name if name.endswith(".toml") else f"{name}.toml")
        if dest.exists() and not force:
            raise DesignError("NAME", f"{dest} exists; pass --force to overwrite it")
        text = src.read_text(encoding="utf-8")
        stem = dest.stem
        lines = [f'name = "{stem}"' if ln.startswith("name = ") else ln for ln in text.splitlines()]
        dest.write_text("\n".join(lines) + "\n", encoding="utf-8")
    except Exception as exc:  # noqa: BLE001
        _fail(exc)
    click.echo(f"wrote {dest} (from template {template!r})")


@cli.command()
def templates() -> None:
    """List the design templates, one line each."""
    from gearcad.config import read_toml, template_names, template_path

    for name in template_names():
        meta = read_toml(template_path(name)).get("meta", {})
        click.echo(f"{name:<14} {meta.get('description', '')}")


def main(argv: list[str] | None = None) -> None:
    """Console entry point."""
    try:
        cli.main(args=argv, prog_name="gearcad", standalone_mode=True)
    except SystemExit:
        raise


if __name__ == "__main__":  # pragma: no cover
    main()
