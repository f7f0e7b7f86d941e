# Shared by scripts/coadapt and scripts/test: install what is missing, then
# configure (once) and build (incrementally). Sourced, not run.
set -euo pipefail

COADAPT_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
COADAPT_BUILD=${COADAPT_BUILD_DIR:-$COADAPT_ROOT/build}
# ccache hashes relative paths under the checkout: clones in other places share the cache.
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$COADAPT_ROOT}

# Debian 12 packages coadapt builds with.
COADAPT_PACKAGES=(cmake ninja-build g++ ccache pkg-config
  libdeal.ii-dev libhypre-dev libcgal-dev libeigen3-dev
  libgmsh-dev libmuparser-dev libpng-dev nlohmann-json3-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev
  openmpi-bin libopenmpi-dev librsvg2-bin python3-meshio clang-format)

coadapt_ensure_packages() {
  local missing=() p
  for p in "${COADAPT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "coadapt: installing missing Debian packages: ${missing[*]}" >&2
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo=sudo
    $sudo apt-get update -q
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
  fi
}

coadapt_build() {
  if [ ! -f "$COADAPT_BUILD/build.ninja" ]; then
    cmake -S "$COADAPT_ROOT" -B "$COADAPT_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@"
  fi
  cmake --build "$COADAPT_BUILD" -j"$(nproc)"
}

# OpenMPI refuses to run as root without these (CI and these machines run as root).
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
