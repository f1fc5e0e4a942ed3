#!/usr/bin/env bash
# Installs the add-on (with its built native module) into the user's Blender
# add-ons folder and enables it there.
#   scripts/install-addon.sh [BLENDER]
set -euo pipefail
blender=${1:-blender}
here=$(cd "$(dirname "$0")/.." && pwd)
if ! ls "$here"/addon/popup_book/_popup_native*.so >/dev/null 2>&1; then
  echo "install-addon: the native module is not built; run make build first" >&2
  exit 1
fi
addons=$("$blender" -b --factory-startup --python-expr \
  "import bpy; print('POPUP_ADDONS=' + bpy.utils.user_resource('SCRIPTS', path='addons', create=True))" 2>/dev/null \
  | sed -n 's/^POPUP_ADDONS=//p' | head -n 1)
if [ -z "$addons" ]; then
  echo "install-addon: could not ask $blender where its add-ons go" >&2
  exit 1
fi
rm -rf "$addons/popup_book"
mkdir -p "$addons/popup_book"
(cd "$here/addon/popup_book" && find . -name __pycache__ -prune -o -type f -print | while read -r f; do
  mkdir -p "$addons/popup_book/$(dirname "$f")"; cp "$f" "$addons/popup_book/$f"; done)
"$blender" -b --python-exit-code 1 --python-expr \
  "import addon_utils, bpy; addon_utils.enable('popup_book', default_set=True, handle_error=None); \
import popup_book.solver as n; assert n.module is not None, n.problem; bpy.ops.wm.save_userpref()" >/dev/null
echo "install-addon: installed in $addons/popup_book and enabled (3D View > Sidebar > Pop-up)"
