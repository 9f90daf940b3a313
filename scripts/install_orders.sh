#!/usr/bin/env bash
# cadquery and gearcad installed one after the other with pip, in both orders, each in a fresh environment:
#   gearcad first, then cadquery: both import (cadquery's OCP build with VTK is written last);
#   cadquery first, then gearcad: build123d's cadquery-ocp-novtk overwrites cadquery's OCP files and
#   `import cadquery` fails; `gearcad doctor` must exit 1 and print the repair command, which is run as
#   printed, after which the doctor must be content and both must import.
#
# Fast: the two orders differ only in the five distributions that own or pull in the conflicting `OCP`
# package (cadquery, cadquery-ocp, cadquery-ocp-novtk, build123d, gearcad). Every other dependency (numpy,
# scipy, vtk, casadi, ...) is taken from SOURCE (default .venv-cq, which .ci/run has just built with cadquery
# and gearcad installed at once): a base folder links SOURCE's site-packages without those five, and each
# order environment sees it after its own site-packages, the way `--system-site-packages` sees the system's.
# pip then finds the common dependencies satisfied there and installs only the five, in the user's order, into
# the order environment itself; nothing is written to SOURCE or the base. Controls: before the first pip
# command an order environment must import numpy (the base is seen) and must not import OCP, cadquery or
# build123d (the base holds none of them).
#
# Wheels come from a wheelhouse (GEARCAD_WHEELHOUSE, default ~/.cache/gearcad-wheels: the package index here
# sends the large OCP wheels uncacheable); the index is asked only for what it lacks.
#
#   bash scripts/install_orders.sh [SOURCE_VENV]
set -euo pipefail
cd "$(dirname "$0")/.."
SOURCE=${1:-.venv-cq}
WHEELS=${GEARCAD_WHEELHOUSE:-$HOME/.cache/gearcad-wheels}
CADQUERY='cadquery>=2.8,<2.9'
GEARCAD='.[test]'
ROOT=$PWD
BASE=$ROOT/.venv-order-base
export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_COMPILE=1

[ -x "$SOURCE/bin/python" ] || { echo "install orders: no environment $SOURCE (scripts/bootstrap.sh makes it)" >&2; exit 1; }
PY=$(readlink -f "$SOURCE/bin/python")  # the interpreter SOURCE was made with (a venv's python links to it)

# The base: SOURCE's site-packages entries, linked, without the files of the five distributions.
rm -rf "$BASE"
mkdir -p "$BASE"
"$SOURCE/bin/python" - "$BASE" <<'EOF'
import importlib.metadata as md
import os
import sys
import sysconfig
from pathlib import Path

base = Path(sys.argv[1])
site = Path(sysconfig.get_paths()["purelib"])
owned = {"cadquery", "cadquery-ocp", "cadquery-ocp-novtk", "build123d", "gearcad", "pip", "setuptools", "wheel"}
skip, found = set(), set()
for dist in md.distributions():
    name = dist.metadata["Name"].lower().replace("_", "-")
    if name in owned:
        found.add(name)
        skip.update(f.parts[0] for f in dist.files or [] if f.parts[0] != "..")  # "../../bin/x": scripts
missing = owned - found - {"wheel", "setuptools"}
if missing:
    sys.exit(f"install orders: {sorted(missing)} not installed in the source environment")
linked = 0
for entry in site.iterdir():
    if entry.name not in skip and entry.name != "__pycache__":
        os.symlink(entry, base / entry.name)
        linked += 1
print(f"base: {linked} entries of {site} linked, {len(skip)} of the five distributions (and pip) left out")
EOF

fresh() {  # a fresh venv at $1 that sees the base after its own site-packages
    rm -rf "$1"
    "$PY" -m venv "$1"
    local site
    site=$("$1/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
    echo "import site; site.addsitedir('$BASE')" > "$site/zz-gearcad-order-base.pth"
    # cadquery-ocp's libraries find VTK's by RUNPATH $ORIGIN/../vtkmodules (and ../vtk.libs): beside OCP itself
    local e
    for e in vtkmodules vtk.libs; do
        if [ -e "$BASE/$e" ]; then ln -s "$BASE/$e" "$site/$e"; fi
    done
    # controls (run in the venv's folder: the repository's own gearcad/ is not on the path there): the base is
    # seen, and it holds neither OCP build nor cadquery, build123d or gearcad
    (cd "$1" && bin/python -c 'import numpy, scipy, vtk')
    for m in OCP cadquery build123d gearcad; do
        if (cd "$1" && bin/python -c "import $m") 2>/dev/null; then
            echo "install orders: $m imports in the fresh environment $1 before it was installed" >&2
            exit 1
        fi
    done
}
install() {  # pip install into venv $1 from the wheelhouse; fetch what it lacks first (only then is the index asked)
    local venv=$1
    shift
    local pip=("$venv/bin/python" -m pip)
    echo "  pip install $*"
    if ! "${pip[@]}" install --quiet --no-index --find-links "$WHEELS" "$@" 2>/dev/null; then
        mkdir -p "$WHEELS"
        local what=("$@")
        [ "$1" = "-e" ] && what=("${@:2}" "setuptools>=77" wheel)  # pyproject.toml [build-system]
        "${pip[@]}" download --quiet -d "$WHEELS" "${what[@]}"
        "${pip[@]}" install --quiet --no-index --find-links "$WHEELS" "$@"
    fi
}
both_import() {  # cadquery with its VTK bindings, and gearcad's cadquery adapter on a gearcad solid (as installed)
    (cd "$1" && bin/python -) <<'EOF'
import build123d
import cadquery as cq
from OCP.IVtkOCC import IVtkOCC_Shape  # noqa: F401  (what the no-VTK build lacks)

import gearcad
from gearcad.cad.cq_adapter import part_workplane
from gearcad.cad.part import DrivePart

solid = build123d.Solid.make_box(1.0, 2.0, 3.0)
wp = part_workplane(DrivePart(name="box", shape=solid, expected_solids=1, color=(0.5, 0.5, 0.5), sketch=None,
                              section_z=1.5, z_range=(0.0, 3.0), loops={}, sketch_deviation=0.0))
assert abs(wp.val().Volume() - 6.0) < 1e-9 and cq.Workplane().box(1, 1, 1).val().isValid()
print(f"  both import: cadquery {cq.__version__}, build123d {build123d.__version__}, gearcad {gearcad.__version__}")
EOF
}

echo "== install order: gearcad, then cadquery (.venv-order-gearcad-first)"
venv=$ROOT/.venv-order-gearcad-first
fresh $venv
install $venv -e "$GEARCAD"
install $venv "$CADQUERY"
$venv/bin/gearcad doctor > $venv/doctor.txt || { cat $venv/doctor.txt; echo "install orders: doctor failed" >&2; exit 1; }
both_import $venv

echo "== install order: cadquery, then gearcad (.venv-order-cadquery-first)"
venv=$ROOT/.venv-order-cadquery-first
fresh $venv
install $venv "$CADQUERY"
install $venv -e "$GEARCAD"
if $venv/bin/gearcad doctor > $venv/doctor.txt; then
    cat $venv/doctor.txt
    echo "install orders: expected gearcad doctor to find cadquery broken after this order" >&2
    exit 1
fi
if (cd $venv && bin/python -c 'import cadquery') 2>/dev/null; then
    echo "install orders: cadquery imports although the doctor says it cannot" >&2
    exit 1
fi
repair=$(sed -n 's/^repair: //p' $venv/doctor.txt)
[ -n "$repair" ] || { cat $venv/doctor.txt; echo "install orders: the doctor printed no repair command" >&2; exit 1; }
echo "  gearcad doctor found the broken state (exit 1); its repair command, as printed: $repair"
PIP_NO_INDEX=1 PIP_FIND_LINKS=$WHEELS $repair --quiet
$venv/bin/gearcad doctor > $venv/doctor.txt || { cat $venv/doctor.txt; echo "install orders: still broken" >&2; exit 1; }
both_import $venv
echo "install orders: both orders end with cadquery and gearcad importing"
