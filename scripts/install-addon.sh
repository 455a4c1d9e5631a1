#!/usr/bin/env bash
# Builds (if needed), packages and installs the AutoDT add-on into the user's Blender, enabled and
# saved in the user preferences. BLENDER=path selects another Blender than the one on PATH.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${AUTODT_BUILD_DIR:-$root/build}"
blender="${BLENDER:-blender}"
ls "$build"/python/autodt/_autodt*.so >/dev/null 2>&1 || bash "$root/scripts/build.sh"
bash "$root/scripts/package-addon.sh" >/dev/null
"$blender" --background --python-exit-code 1 --python-expr "
import bpy, sys
bpy.ops.preferences.addon_install(filepath=r'''$build/autodt_blender.zip''', overwrite=True)
bpy.ops.preferences.addon_enable(module='autodt_blender')
import autodt_blender.native as n
problem = n.problem()
if problem:
    print('install-addon: installed, but: ' + problem, file=sys.stderr)
    sys.exit(1)
bpy.ops.wm.save_userpref()
print('install-addon: AutoDT installed and enabled in ' + bpy.utils.user_resource('SCRIPTS', path='addons'))
" 2>&1 | grep -E "install-addon|Error|error" || true
test "${PIPESTATUS[0]}" -eq 0
