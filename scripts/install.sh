#!/usr/bin/env bash
# Install everything egbench needs on a fresh Debian 12 machine: off-screen GL for MuJoCo (EGL, with OSMesa as a
# fallback) and Vulkan for SAPIEN (lavapipe), then the Python packages (torch pinned to the CPU build 2.13.0 via the
# `learning` extra; every extra: `all`) into a virtual environment, .venv: Debian's python3 is externally managed (PEP 668) and refuses
# pip installs into it. EGBENCH_PYTHON names the interpreter the environment is made from (default python3),
# EGBENCH_VENV its folder (default .venv). The environment sees the interpreter's own packages
# (--system-site-packages), so what that interpreter already has is not downloaded again.
set -euo pipefail
cd "$(dirname "$0")/.."

SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
apt_lists_fresh=0
apt_install() {
  [ "$apt_lists_fresh" -eq 1 ] || { $SUDO apt-get update -qq; apt_lists_fresh=1; }
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "$@"
}

SYSTEM_PACKAGES=(libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 libvulkan1)
missing=()
for pkg in "${SYSTEM_PACKAGES[@]}"; do
  dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
[ ${#missing[@]} -eq 0 ] || apt_install "${missing[@]}"

# SAPIEN renders with Vulkan; without a GPU that is Mesa's lavapipe, which needs Mesa >= 23 (Debian 12 ships 22.3,
# which lacks a Vulkan feature SAPIEN requires). Debian 12 gets Mesa 25 from bookworm-backports.
mesa_vulkan=$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null || true)
if [ -z "$mesa_vulkan" ] || dpkg --compare-versions "$mesa_vulkan" lt 23; then
  . /etc/os-release
  if [ "${VERSION_CODENAME:-}" = "bookworm" ]; then
    if ! grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/; then
      # Backports from the same mirror the machine's bookworm packages come from.
      mirror=$(apt-get indextargets --format '$(REPO_URI) $(RELEASE)' | awk '$2 == "bookworm" {print $1; exit}')
      [ -n "$mirror" ] || { echo "install.sh: no apt source for bookworm to add bookworm-backports beside" >&2; exit 1; }
      printf '%s\n' "Types: deb" "URIs: ${mirror}" "Suites: bookworm-backports" "Components: main" \
        "Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg" \
        | $SUDO tee /etc/apt/sources.list.d/bookworm-backports.sources >/dev/null
      apt_lists_fresh=0
    fi
    apt_install -t bookworm-backports mesa-vulkan-drivers
  else
    apt_install mesa-vulkan-drivers
  fi
fi

PYTHON=${EGBENCH_PYTHON:-python3}
VENV=${EGBENCH_VENV:-.venv}
# Debian splits ensurepip (which venv needs) into python3-venv.
if ! "$PYTHON" -c 'import ensurepip, venv' >/dev/null 2>&1; then
  apt_install python3-venv
fi
[ -x "$VENV/bin/python" ] || "$PYTHON" -m venv --system-site-packages "$VENV"
"$VENV/bin/python" -m pip install -q --upgrade pip
"$VENV/bin/python" -m pip install -q -e '.[dev,all]'
# rerun's CLI asks about analytics on first use; keep CI logs and offline machines quiet.
"$VENV/bin/rerun" analytics disable >/dev/null 2>&1 || true
echo "egbench installed in $VENV: $("$VENV/bin/python" -c 'import egbench; print(egbench.__version__)')"
