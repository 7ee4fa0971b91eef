#!/usr/bin/env bash
# Installs the Debian libraries that otmorph's wheels load at run time, where missing:
#   libusb-1.0-0   open3d imports it at start-up
#   libegl1, libegl-mesa0, libgl1-mesa-dri   offscreen rendering through EGL (pyrender)
#   libosmesa6     the OSMesa fallback for offscreen rendering
# Packages named as arguments are required instead (make browser: chromium, for the tests).
# As root it uses apt-get; otherwise it names the packages to install and fails.
set -euo pipefail

required=(libusb-1.0-0 libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6)
if (($# > 0)); then
  required=("$@")
fi
missing=()
for package in "${required[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done

if ((${#missing[@]} == 0)); then
  exit 0
fi

if ! command -v apt-get >/dev/null 2>&1; then
  echo "otmorph needs these system libraries, and this is not a Debian-like system: ${missing[*]}" >&2
  echo "Install their equivalents with your package manager, then run the command again." >&2
  exit 1
fi

if [[ $(id -u) -ne 0 ]]; then
  echo "otmorph needs these Debian packages, which are missing: ${missing[*]}" >&2
  echo "Install them with: sudo apt-get install -y ${missing[*]}" >&2
  exit 1
fi

echo "Installing system libraries: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
