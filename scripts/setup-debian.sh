#!/usr/bin/env bash
# Installs the Debian 12 packages the workbench needs (as root), or prints the one command to run.
set -euo pipefail
PKGS=(freecad openscad python3-dev python3-venv python3-numpy python3-serial python3-pytest
      python3-hypothesis python3-pytest-xdist libgtest-dev libgmp-dev cmake g++ make poppler-utils xvfb xauth
      clang libclang-rt-14-dev libomp-14-dev)   # clang + libFuzzer + its OpenMP: make fuzz
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ]; then
  echo "appel: error: missing Debian packages; run: sudo apt-get install -y ${missing[*]}" >&2
  exit 2
fi
echo "installing: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
