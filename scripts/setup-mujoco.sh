#!/bin/sh
# Installs MuJoCo 3.17.0's shared library and headers inside the project, from the
# PyPI wheel `mujoco==3.17.0`, into third_party/mujoco/{lib,include}.
# Idempotent: when the library is already there it does nothing and exits 0.
# No sudo, nothing system-wide. Needs python3 with pip (only the first time).
set -eu
VERSION=3.17.0
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DEST="$ROOT/third_party/mujoco"
LIB="$DEST/lib/libmujoco.so.$VERSION"

if [ -f "$LIB" ] && [ -L "$DEST/lib/libmujoco.so" ] && [ -f "$DEST/include/mujoco/mujoco.h" ]; then
    exit 0
fi

if ! command -v python3 >/dev/null 2>&1; then
    echo "setup-mujoco: python3 not found; it is needed once to fetch the PyPI wheel mujoco==$VERSION" >&2
    exit 1
fi
if ! python3 -m pip --version >/dev/null 2>&1; then
    echo "setup-mujoco: python3 has no pip (try: python3 -m ensurepip --user); it is needed once to fetch mujoco==$VERSION" >&2
    exit 1
fi

TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
echo "setup-mujoco: fetching mujoco==$VERSION from PyPI" >&2
python3 -m pip download --quiet --no-deps --only-binary=:all: "mujoco==$VERSION" -d "$TMP" >&2
WHEEL=$(ls "$TMP"/mujoco-"$VERSION"-*.whl | head -n 1)
python3 - "$WHEEL" "$TMP/x" <<'PY'
import sys, zipfile
wheel, out = sys.argv[1], sys.argv[2]
with zipfile.ZipFile(wheel) as z:
    names = [n for n in z.namelist()
             if n.startswith("mujoco/include/") or n.startswith("mujoco/libmujoco.so")]
    if not any(n.startswith("mujoco/libmujoco.so") for n in names):
        sys.exit("setup-mujoco: the wheel holds no mujoco/libmujoco.so*")
    for n in names:
        z.extract(n, out)
PY
rm -rf "$DEST"
mkdir -p "$DEST/lib"
cp "$TMP/x/mujoco/libmujoco.so.$VERSION" "$DEST/lib/"
cp -r "$TMP/x/mujoco/include" "$DEST/include"
ln -s "libmujoco.so.$VERSION" "$DEST/lib/libmujoco.so"
echo "setup-mujoco: installed MuJoCo $VERSION in $DEST" >&2
