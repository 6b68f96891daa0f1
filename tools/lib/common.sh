# Shared by tools/demo, tools/test and tools/bench: dependency check, configure, build.
# Sourced, not run.

UVMS_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
UVMS_BUILD_DIR=${UVMS_BUILD_DIR:-$UVMS_ROOT/build}

# Debian 12 packages the build, tests, benchmarks and plots need.
UVMS_APT_PACKAGES=(
  cmake g++ make pkg-config
  libfastrtps-dev fastddsgen fastdds-tools
  libeigen3-dev libspdlog-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev libfuzzylite-dev
  python3 python3-matplotlib python3-numpy docker-compose tmux
  cyclonedds-dev cyclonedds-tools tcpdump openssl iproute2 nftables
)

uvms_log() { printf '[uvms] %s\n' "$*" >&2; }

# Installs missing packages when root; otherwise prints the one apt line and fails.
uvms_ensure_packages() {
  local missing=() p
  for p in "${UVMS_APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -eq 0 ]; then
    uvms_log "installing: ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >/dev/null
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  else
    uvms_log "missing Debian packages; run:"
    printf 'sudo apt-get install -y %s\n' "${missing[*]}" >&2
    return 1
  fi
}

# Configures (once) and builds Release into $UVMS_BUILD_DIR. Extra args go to the build.
uvms_build() {
  if [ ! -f "$UVMS_BUILD_DIR/CMakeCache.txt" ]; then
    cmake -S "$UVMS_ROOT" -B "$UVMS_BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=ON >/dev/null
  fi
  cmake --build "$UVMS_BUILD_DIR" -j "${UVMS_JOBS:-$(nproc)}" "$@"
}
