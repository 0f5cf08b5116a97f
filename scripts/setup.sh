#!/usr/bin/env bash
# Installs, with apt-get, the Debian packages aerom needs; only those missing. Idempotent.
# Runs as root (or through sudo when it is available). Debian 12 (bookworm).
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libceres-dev libsundials-dev
  liburdfdom-dev libconsole-bridge-dev libtinyxml2-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev libpagmo-dev libnlopt-dev libglpk-dev libboost-dev libfcl-dev libassimp-dev libqhull-dev
  python3-numpy python3-matplotlib python3-pybind11 python3-dev
  python3-yaml python3-dask python3-distributed python3-pandas
  libjs-three ffmpeg chromium chromium-driver python3-selenium
  clang
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} Debian packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "setup: need root (or sudo) to install: ${missing[*]}" >&2; exit 1
  fi
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq "${missing[@]}"
