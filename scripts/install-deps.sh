#!/usr/bin/env bash
# Installs every Debian 12 package AquaEV needs to build, test, benchmark and plot.
# Idempotent and non-interactive; run as root (or with sudo available).
#   scripts/install-deps.sh            build + test + optional readers
#   AQUAEV_MINIMAL=1 scripts/install-deps.sh   core build only (no ROS bag, ROS node, HDF5, plots)
set -euo pipefail

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null 2>&1 || { echo "install-deps: run as root or install sudo" >&2; exit 2; }
  SUDO="sudo"
fi

core=(
  build-essential cmake ninja-build ccache pkg-config git clang-format
  libeigen3-dev libopencv-dev libceres-dev libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev
  nlohmann-json3-dev libtbb-dev libgtest-dev libgmock-dev libbenchmark-dev
)
optional=(
  librosbag-dev python3-rosbag python3-genpy python3-roslib
  libhdf5-dev hdf5-filter-plugin-blosc-serial liblz4-dev libzstd-dev libbz2-dev
  python3-numpy python3-matplotlib python3-yaml python3-h5py gnuplot-nox
  clang libclang-rt-14-dev  # libFuzzer targets (fuzz/, AQUAEV_BUILD_FUZZERS)
  # the live ROS1 node (aquaev_node, docs/ros.md): roscore/roslaunch/rostopic, the client library
  # and the published message types (C++ headers; Python classes for rostopic hz/echo, with
  # python3-geometry-msgs, which python3-nav-msgs needs but does not depend on); rviz is
  # not needed to build or test (install it to view)
  ros-core libroscpp-dev libtopic-tools-dev libtf2-ros-dev libnav-msgs-dev libsensor-msgs-dev
  libgeometry-msgs-dev libdiagnostic-msgs-dev python3-nav-msgs python3-geometry-msgs
  python3-sensor-msgs python3-diagnostic-msgs
)

pkgs=("${core[@]}")
[ "${AQUAEV_MINIMAL:-0}" = "1" ] || pkgs+=("${optional[@]}")

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#pkgs[@]} packages already installed"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
# Refresh the package lists only when they are missing or older than a day.
if [ -z "$(find /var/lib/apt/lists -maxdepth 1 -name '*Packages*' -mtime -1 2>/dev/null | head -n 1)" ]; then
  $SUDO apt-get update -q
fi
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
