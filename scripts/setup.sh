#!/usr/bin/env bash
# One-command set-up on Debian 12: install the Debian packages the build needs, build tcpfinger
# (library, CLI, tests, benchmarks) and run the bundled example.
#   bash scripts/setup.sh            (as root, or a user with sudo)
# Environment: BUILD_DIR (default build), SKIP_APT=1 to skip the package install.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
if [ "${SKIP_APT:-0}" != 1 ]; then
  SUDO=""
  if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  # shellcheck disable=SC2046
  $SUDO apt-get install -y -qq $(grep -v '^#' scripts/debian-packages.txt) >/dev/null
fi
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DTCPFINGER_WERROR=ON
cmake --build "$BUILD_DIR" -j2
mkdir -p results
"$BUILD_DIR"/apps/tcpfinger simulate examples/reference_finger_fis.toml -o results/reference_finger_fis.csv
echo "setup done: results/reference_finger_fis.csv (and its run record results/reference_finger_fis.config.toml)"
