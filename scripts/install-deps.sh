#!/usr/bin/env bash
# Installs every Debian 12 package PointCull needs to build, test and run its demo.
# This is the one list of dependencies: README, .ci/run and the Dockerfile all call it.
# Idempotent: packages already present are skipped without touching the network.
#
#   scripts/install-deps.sh            build + test + demo packages, and the arm64 robot SDK's
#   scripts/install-deps.sh --build    build + test + demo packages only (the image's build stage)
#   scripts/install-deps.sh --runtime  only the shared libraries the server needs at run time
set -euo pipefail

build_packages=(
  build-essential cmake ninja-build ccache pkg-config git ca-certificates
  protobuf-compiler protobuf-compiler-grpc libprotobuf-dev libgrpc++-dev
  libpcl-dev libeigen3-dev libsvm-dev prometheus-cpp-dev libdraco-dev zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev gnuplot-nox prometheus nginx docker-compose clang
  libsensor-msgs-dev pybind11-dev python3-dev python3-numpy python3-pytest
  crossbuild-essential-arm64 qemu-user-static file
  python3-grpcio python3-protobuf draco nodejs dnsmasq-base
)
# The Node example's npm: Debian's, unless an npm came with another Node.js (NodeSource's nodejs
# bundles one and conflicts with Debian's npm package).
if ! command -v npm >/dev/null; then build_packages+=(npm); fi
# kubectl renders and dry-runs the Kubernetes overlays (kubectl 1.20's kustomize v2; the overlays
# are written for it and for later ones): Debian's, unless a kubectl is already installed (a cloud
# SDK's), which the package would overwrite.
if ! command -v kubectl >/dev/null; then build_packages+=(kubernetes-client); fi
runtime_packages=(
  libgrpc++1.51 libgrpc29 libprotobuf32 libsvm3 libdraco7
  libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0
  libpcl-common1.13 libpcl-io1.13 libpcl-octree1.13 libpcl-filters1.13
  libpcl-segmentation1.13 libpcl-features1.13 libpcl-search1.13 libpcl-kdtree1.13
  libpcl-sample-consensus1.13 libgomp1 tini
)

# The robot SDK cross-built for arm64 with its session and Draco (tests/integration/
# cross_arm64_test.sh): Debian's arm64 libraries installed beside this machine's (multiarch).
# libgomp1:arm64 because the programs then run under qemu on that arm64 C library, not the
# cross toolchain's (see cmake/aarch64-linux-gnu.cmake).
arm64_packages=(libgrpc++-dev:arm64 libprotobuf-dev:arm64 libdraco-dev:arm64 libgomp1:arm64 zlib1g-dev:arm64)

packages=("${build_packages[@]}" "${arm64_packages[@]}")
case "${1:-}" in
  --runtime) packages=("${runtime_packages[@]}") ;;
  --build) packages=("${build_packages[@]}") ;;
esac

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
if [[ " ${missing[*]} " == *":arm64 "* ]] && ! dpkg --print-foreign-architectures | grep -qx arm64; then
  "${sudo_cmd[@]}" dpkg --add-architecture arm64
fi
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
