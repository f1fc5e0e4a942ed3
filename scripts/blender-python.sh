#!/usr/bin/env bash
# Prints the Python interpreter whose ABI matches the one Blender embeds, so
# that the native module builds for it. Falls back to /usr/bin/python3.
set -u
fallback=/usr/bin/python3
if command -v blender >/dev/null 2>&1; then
  version=$(timeout 120 blender -b --factory-startup --python-expr \
    'import sys; print("POPUP_PY=%d.%d" % sys.version_info[:2])' 2>/dev/null | sed -n 's/^POPUP_PY=//p' | head -n 1)
  if [ -n "$version" ] && [ -x "/usr/bin/python$version" ]; then
    echo "/usr/bin/python$version"
    exit 0
  fi
  if [ -n "$version" ]; then
    echo "blender-python: Blender runs Python $version but /usr/bin/python$version is missing; using $fallback" >&2
  fi
fi
echo "$fallback"
