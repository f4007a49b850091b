#!/usr/bin/env bash
# Installs everything chute needs to build and test, from Debian packages.
# Idempotent: when every package is already installed it does not touch apt
# at all (no root needed, no network), so it can open every build command.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libeigen3-dev libhdf5-dev libspdlog-dev libgtest-dev libgmock-dev libsqlite3-dev zlib1g-dev
  hdf5-tools python3-h5py python3-numpy
  python3-matplotlib python3-grpcio python3-protobuf python3-pytest
  openssl
  # The web view (chuted --http-listen) and its tests in headless Chromium.
  libcpp-httplib-dev libjs-chart.js chromium chromium-driver python3-selenium
  # The Slurm tests (ctest -L slurm) start a private single-node cluster.
  slurmctld slurmd slurm-client munge
)

missing=()
for pkg in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$pkg" 2>/dev/null || true)
  [[ "$status" == installed ]] || missing+=("$pkg")
done

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages already installed" >&2
  exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
sudo=()
if ((EUID != 0)); then
  command -v sudo > /dev/null || { echo "install-deps: not root and no sudo" >&2; exit 1; }
  sudo=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q
"${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
