#!/usr/bin/env bash
# Create (or reuse) the project's virtual environment in .venv and install gearcad into it.
# Re-running is cheap: the install is skipped while pyproject.toml and constraints.txt are unchanged.
# GEARCAD_VENV (default .venv) and GEARCAD_EXTRAS (default test) select another environment,
# e.g. GEARCAD_VENV=.venv-cq GEARCAD_EXTRAS=test,cadquery for the cadquery one.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if ! "$PY" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
    echo "gearcad needs Python >= 3.11 (found: $("$PY" --version 2>&1))" >&2
    exit 1
fi
# OpenCASCADE (both cadquery-ocp builds) links libGL and libX11 even without a screen.
if ! ldconfig -p 2>/dev/null | grep -q 'libGL.so.1' || ! ldconfig -p 2>/dev/null | grep -q 'libX11.so.6'; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        echo "installing libgl1 libx11-6 (needed by OpenCASCADE)" >&2
        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libgl1 libx11-6 >/dev/null
    else
        echo "warning: libGL.so.1/libX11.so.6 missing; install them (Debian: apt-get install libgl1 libx11-6)" >&2
    fi
fi
VENV=${GEARCAD_VENV:-.venv}
EXTRAS=${GEARCAD_EXTRAS:-test}
if [ ! -x "$VENV/bin/python" ]; then
    echo "creating $VENV" >&2
    "$PY" -m venv "$VENV"
fi
stamp="$VENV/.gearcad-installed"
# constraints.txt pins the exact versions the output snapshot was made with (see its header)
want="$(cat pyproject.toml constraints.txt | sha256sum | cut -d' ' -f1) $EXTRAS"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    echo "installing gearcad[$EXTRAS] and its dependencies into $VENV" >&2
    "$VENV/bin/python" -m pip install --quiet --upgrade pip
    "$VENV/bin/python" -m pip install --quiet -c constraints.txt -e ".[$EXTRAS]"
    echo "$want" > "$stamp"
fi
