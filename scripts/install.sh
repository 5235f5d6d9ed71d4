#!/usr/bin/env bash
# Install everything egbench needs on a fresh Debian 12 machine: off-screen GL for MuJoCo (EGL, with OSMesa as a
# fallback), then the Python packages (torch pinned to the CPU build 2.13.0 via the `learning` extra).
set -euo pipefail
cd "$(dirname "$0")/.."

SYSTEM_PACKAGES=(libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6)
missing=()
for pkg in "${SYSTEM_PACKAGES[@]}"; do
  dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi

python3 -m pip install -q --upgrade pip
python3 -m pip install -q -e '.[dev,learning]'
# rerun's CLI asks about analytics on first use; keep CI logs and offline machines quiet.
rerun analytics disable >/dev/null 2>&1 || true
echo "egbench installed: $(python3 -c 'import egbench; print(egbench.__version__)')"
