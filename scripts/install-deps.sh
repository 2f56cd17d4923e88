#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs every Debian 12 package that Hapticon's build, tests and console need.
# Idempotent and non-interactive: when everything is already installed it does nothing (no
# apt-get at all); otherwise it runs apt-get update and installs what is missing. Uses sudo
# when not run as root.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git clang-format
  # core libraries
  libeigen3-dev nlohmann-json3-dev libcli11-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  # the Qt console (qt6-datavisualization-dev's CMake package needs qt6-declarative-dev)
  qt6-base-dev qt6-charts-dev qt6-datavisualization-dev qt6-declarative-dev libqt6opengl6-dev
  qt6-qpa-plugins
  # the DDS transport (ROS 2 topics, HAPTICON_WITH_DDS): Cyclone DDS and its IDL compiler
  cyclonedds-dev cyclonedds-tools
  # rendered text on a minimal machine, and a display for tests of 3D views
  fonts-dejavu-core fontconfig xvfb xauth libgl1-mesa-dri libglx-mesa0
  # the Debian package: man pages from --help, and the checks of the package, the desktop entry
  # and the AppStream metadata
  help2man lintian desktop-file-utils appstream
)

missing=()
for package in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Abbrev}' "$package" 2>/dev/null || true)
  [[ "$status" == ii* ]] || missing+=("$package")
done

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages are installed"
  exit 0
fi

if ((EUID == 0)); then
  sudo=()
elif command -v sudo >/dev/null 2>&1; then
  sudo=(sudo)
else
  echo "install-deps: need root or sudo to install: ${missing[*]}" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q
"${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
  "${missing[@]}"
