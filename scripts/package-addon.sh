#!/usr/bin/env bash
# Builds the installable Blender add-on: build/addon/autodt_blender/ (the add-on with the native
# module inside, usable in place) and build/autodt_blender.zip (Edit > Preferences > Add-ons > Install).
# Needs the Python module built (scripts/build.sh); quick, safe to repeat.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${AUTODT_BUILD_DIR:-$root/build}"
package="$build/python/autodt"
if ! ls "$package"/_autodt*.so >/dev/null 2>&1; then
  echo "package-addon: the native module is not built ($package/_autodt*.so); run: bash scripts/build.sh" >&2
  exit 1
fi
stage="$build/addon"
rm -rf "$stage.tmp"
mkdir -p "$stage.tmp"
cp -r "$root/addon/autodt_blender" "$stage.tmp/"
mkdir -p "$stage.tmp/autodt_blender/autodt"
cp "$package"/*.py "$stage.tmp/autodt_blender/autodt/"
for so in "$package"/_autodt*.so; do
  strip --strip-unneeded -o "$stage.tmp/autodt_blender/autodt/$(basename "$so")" "$so"
done
find "$stage.tmp" -name __pycache__ -prune -exec rm -rf {} +
rm -rf "$stage"
mv "$stage.tmp" "$stage"
zip="$build/autodt_blender.zip"
/usr/bin/python3 - "$stage" "$zip" <<'PY'
import os, sys, zipfile
stage, out = sys.argv[1], sys.argv[2]
tmp = out + ".tmp"
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    for folder, _, files in sorted(os.walk(stage)):
        for name in sorted(files):
            path = os.path.join(folder, name)
            z.write(path, os.path.relpath(path, stage))
os.replace(tmp, out)
PY
echo "package-addon: $zip"
