#!/usr/bin/env bash
# Install everything dlivo needs to build, test and run on Debian 12, from Debian's packages.
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
packages=(
  build-essential cmake ninja-build git clang-format python3 python3-numpy
  python3-matplotlib                                       # scripts/results.py figures
  libeigen3-dev libnanoflann-dev                           # the core
  doctest-dev libbenchmark-dev                             # tests and benchmarks
  libcli11-dev nlohmann-json3-dev libyaml-cpp-dev          # the tools
  libpng-dev libjpeg-dev libdeflate-dev                    # images
  libbz2-dev libroslz4-dev python3-rosbag                  # ROS1 bags without ROS (tests write
                                                           # bags with Debian's python3-rosbag)
  clang libclang-rt-14-dev                                 # libFuzzer targets (tests/fuzz)
)
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${packages[@]}" >/dev/null
echo "dlivo: dependencies installed"
