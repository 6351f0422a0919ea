#!/usr/bin/env bash
# Installs the Debian packages cocarry needs, only those missing. Idempotent; quiet when all is there.
set -euo pipefail
PKGS=(build-essential cmake pkg-config git
      liblcm-dev liblcm-bin liblcm-java libjchart2d-java libglib2.0-dev
      libeigen3-dev libbullet-dev liburdfdom-dev liburdfdom-tools
      nlohmann-json3-dev libcli11-dev libyaml-cpp-dev
      libgtest-dev libbenchmark-dev liborocos-kdl-dev
      default-jdk-headless clang clang-format libclang-rt-14-dev
      python3 python3-numpy python3-matplotlib python3-sklearn
      iproute2 util-linux procps time
      xvfb x11-utils
      libcivetweb-dev nodejs chromium chromium-driver curl)
# Every package a test needs is here (tests/CMakeLists.txt: a test never skips for a missing tool): xvfb and
# x11-utils (xwininfo) for multiproc.spy_headless; liblcm-bin (lcm-logger, lcm-logplayer, lcm-spy), Java and
# libjchart2d-java for the pipeline and spy tests; iproute2 / util-linux (ip, unshare) for the namespace tests;
# libcivetweb-dev (HTTP + WebSocket) for cocarry-viewer, nodejs and npm for its page's assets (npm ci at build time)
# and test clients, chromium (headless, DevTools protocol) and curl for its browser tests; time (GNU time: the
# context switches of every thread of a process) for bench/loop.
# npm: Debian's package, unless the nodejs installed already brings its own npm (NodeSource's does, and conflicts
# with Debian's).
command -v npm >/dev/null 2>&1 || PKGS+=(npm)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then exit 0; fi
if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages: ${missing[*]}; run as root (or: sudo $0)" >&2; exit 1
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
