#!/usr/bin/env bash
# Installs the Debian 12 packages lss-emu needs to build and test.
# Does nothing when everything is present; runs `apt-get update` once otherwise.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libmujoco-dev libqhull-dev
  libboost-dev
  libcli11-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libtomlplusplus-dev
  python3 python3-serial python3-matplotlib
  clang libclang-rt-14-dev
  python3-pytest python3-setuptools python3-venv python3-pip python3-wheel
  curl
  dpkg-dev file             # cpack -G DEB: dpkg-shlibdeps computes Depends, file finds the ELF files
  libjs-three libjs-chart.js libjs-dygraphs chromium chromium-driver python3-selenium python3-pil   # the dashboard page (embedded) and its browser tests
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "setup: installing ${missing[*]}" >&2
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then sudo="sudo"; else
    echo "setup: missing packages (${missing[*]}) and not root; install them and retry" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
