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

# triax_record_result NAME [ARGS]: from here on (call it after the script sets its exit trap),
# the script's output also goes to bench/results/NAME.txt (written whole when the script ends: a run that fails or is stopped
# leaves the last one), after a header naming what the figures depend on: the commit, the CPU
# and its vector extensions, the compiler, the kernels this build runs, the arguments.
triax_record_result() {
  local name=$1
  shift
  TRIAX_RESULT="$TRIAX_ROOT/bench/results/$name.txt"
  mkdir -p "$(dirname "$TRIAX_RESULT")"
  TRIAX_RESULT_TMP=$(mktemp "$TRIAX_RESULT.XXXXXX")
  local commit dirty=""
  commit=$(git -C "$TRIAX_ROOT" rev-parse --short HEAD 2>/dev/null || echo unknown)
  git -C "$TRIAX_ROOT" diff --quiet HEAD 2>/dev/null || dirty=" (with uncommitted changes)"
  {
    echo "# scripts/$name $*"
    echo "# date: $(date -u +%Y-%m-%dT%H:%MZ)"
    echo "# commit: $commit$dirty"
    echo "# cpu: $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) cores"
    echo "# vector extensions: $(grep -o -w -E 'sse4_2|avx2|fma|avx512f|avx512dq|avx512vl|asimd|sve|sve2' /proc/cpuinfo | sort -u | tr '\n' ' ')"
    echo "# compiler: $(${CXX:-c++} --version | head -1)"
    if [[ -x ${TRIAX_BUILD}/bin/triax ]]; then echo "# triax: $("$TRIAX_BUILD/bin/triax" --version | head -1)"; fi
  } >"$TRIAX_RESULT_TMP"
  exec > >(tee -a "$TRIAX_RESULT_TMP") 2>&1
  local previous  # the script's own exit trap, kept
  previous=$(trap -p EXIT | sed -E "s/^trap -- '(.*)' EXIT$/\1/")
  trap "triax_finish_result \$?; $previous" EXIT
}

# Moves the result into place if the script succeeded (called at exit).
triax_finish_result() {
  exec >&- 2>&-  # let tee finish
  wait 2>/dev/null || true
  if [[ $1 -eq 0 ]]; then mv "$TRIAX_RESULT_TMP" "$TRIAX_RESULT"; else rm -f "$TRIAX_RESULT_TMP"; fi
}
