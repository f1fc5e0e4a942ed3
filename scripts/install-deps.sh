#!/usr/bin/env bash
# Installs what popup-book needs on Debian 12 (bookworm) or a close relative.
# Idempotent: quiet when everything is there; uses sudo only when not root.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  pybind11-dev python3-dev python3-pytest python3-numpy
  libeigen3-dev libopencv-dev libcgal-dev nlohmann-json3-dev
  libcairo2-dev libpolyclipping-dev poppler-utils
  googletest libgtest-dev
  blender ffmpeg
)

if [ ! -r /etc/os-release ] || ! command -v dpkg-query >/dev/null 2>&1 || ! command -v apt-get >/dev/null 2>&1; then
  echo "install-deps: this script handles Debian 12 and its relatives (apt, dpkg); install these by hand:" >&2
  echo "  ${packages[*]}" >&2
  exit 1
fi
. /etc/os-release
case "${ID:-} ${ID_LIKE:-}" in
  *debian*|*ubuntu*) ;;
  *) echo "install-deps: $PRETTY_NAME is not Debian-based; install these by hand: ${packages[*]}" >&2; exit 1 ;;
esac

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [ "$status" = "install ok installed" ] || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -eq 0 ]; then
  sudo=()
elif command -v sudo >/dev/null 2>&1; then
  sudo=(sudo)
else
  echo "install-deps: missing ${missing[*]}; run this script as root (no sudo found)" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}"
"${sudo[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
