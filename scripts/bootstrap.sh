#!/usr/bin/env bash
# Installs every Debian package sparseface needs to build, test and train.
# Idempotent: packages already present are skipped by apt-get, and the
# package index is refreshed at most once a day.
#
#   scripts/bootstrap.sh            build + test + bindings dependencies
#   scripts/bootstrap.sh --train    also PyTorch, for train/
set -euo pipefail

want_train=0
for arg in "$@"; do
  case "$arg" in
    --train) want_train=1 ;;
    -h|--help) sed -n '2,8p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "bootstrap: unknown option '$arg' (try --help)" >&2; exit 2 ;;
  esac
done

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git
  # the C++ style (.clang-format), checked in CI by scripts/check_format.sh
  clang-format
  # geometry, I/O, options
  libeigen3-dev libnanoflann-dev nlohmann-json3-dev libcli11-dev
  libpng-dev zlib1g-dev libsodium-dev libtomlplusplus-dev
  # capture: OpenCV StereoSGBM/StereoBM as the comparison for the speckle decoder
  libopencv-calib3d-dev
  # registration: Open3D's ICP as the reference for ours (baselines/open3d; optional in CMake)
  libopen3d-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # oneDNN's int8 convolution, the reference in bench/nn_kernels_bench
  libdnnl-dev
  # the NEON int8 kernels: cross compiler and qemu-user (scripts/test_aarch64.sh)
  g++-aarch64-linux-gnu qemu-user
  # Python bindings (Debian's interpreter, /usr/bin/python3)
  pybind11-dev python3-dev python3-numpy python3-pytest
  # the nn tests export networks with train/export_nn.py and compare against PyTorch
  python3-torch
)
if [ "$want_train" = 1 ]; then
  packages+=(python3-torch python3-matplotlib)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "bootstrap: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
[ "$(id -u)" = 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
stamp=/var/lib/apt/periodic/update-success-stamp
if [ ! -f "$stamp" ] || [ -n "$(find "$stamp" -mmin +1440 2>/dev/null)" ] || [ -z "$(ls -A /var/lib/apt/lists 2>/dev/null | grep -v lock)" ]; then
  $sudo apt-get -o DPkg::Lock::Timeout=900 update -q
fi
echo "bootstrap: installing ${missing[*]}"
$sudo apt-get -o DPkg::Lock::Timeout=900 install -y -q --no-install-recommends "${missing[@]}"
