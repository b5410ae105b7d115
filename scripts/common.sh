# Shared by the scripts in this folder: install what the build needs, configure and build.
# Sourced, not run. Idempotent: installs only what is missing, reuses the build folder.
set -euo pipefail

TRIAX_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
TRIAX_BUILD=${TRIAX_BUILD:-$TRIAX_ROOT/build}
TRIAX_PACKAGES=(build-essential cmake libsimbody-dev libeigen3-dev libcgal-dev libhdf5-dev catch2
                libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libopenmpi-dev openmpi-bin libhwy-dev python3-matplotlib python3-h5py python3-numpy)

triax_install_packages() {
  local missing=()
  for p in "${TRIAX_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    echo "[triax] all packages present"
    return
  fi
  echo "[triax] installing with apt: ${missing[*]}"
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
      echo "[triax] not root: using sudo for apt-get"
      sudo=(sudo)
    else
      echo "[triax] not root and no sudo: run as root: apt-get install -y ${missing[*]}" >&2
      exit 1
    fi
  fi
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

triax_build() {
  echo "[triax] configuring and building in $TRIAX_BUILD"
  cmake -S "$TRIAX_ROOT" -B "$TRIAX_BUILD" -DCMAKE_BUILD_TYPE=Release -DTRIAX_WERROR=ON "$@" >/dev/null
  cmake --build "$TRIAX_BUILD" -j "$(nproc)"
}
