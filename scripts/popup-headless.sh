#!/usr/bin/env bash
# Runs addon/popup_cli.py in Blender without its per-sample render chatter:
#   scripts/popup-headless.sh SOURCE TARGET --out DIR [options of popup_cli.py]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"${BLENDER:-blender}" -b --factory-startup --python-exit-code 1 --python "$here/addon/popup_cli.py" -- "$@" 2>&1 \
  | grep --line-buffered -v -E '^(Fra:|Append frame| Time:|Blender quit|Read prefs|$)'
