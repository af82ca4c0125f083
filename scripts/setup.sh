#!/usr/bin/env bash
# Installs the Debian packages presight needs to build, test and run, and nothing else.
# Idempotent, and a fast no-op when everything is present. Needs root (or sudo) only to install.
set -euo pipefail

PACKAGES=(
  # toolchain
  g++ cmake ninja-build ccache pkgconf git clang-format clang-tidy
  # libraries (docs/architecture.md says why each)
  libeigen3-dev libopencv-dev libspdlog-dev libfmt-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  liborocos-kdl-dev libceres-dev libembree-dev libassimp-dev
  # headless OpenGL through EGL (Mesa llvmpipe where no GPU driver is present)
  libegl-dev libepoxy-dev libegl-mesa0 libgl1-mesa-dri libglfw3-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
)

# One dpkg-query for all packages; a package it does not list, or lists as not installed, is missing.
declare -A installed=()
while read -r name status; do
  [[ "$status" == "installed" ]] && installed["${name%%:*}"]=1
done < <(dpkg-query -W -f='${Package} ${db:Status-Status}\n' "${PACKAGES[@]}" 2>/dev/null || true)
missing=()
for p in "${PACKAGES[@]}"; do
  [[ -n "${installed[$p]:-}" ]] || missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  exit 0
fi

echo "presight setup: installing ${missing[*]}" >&2
SUDO=()
if [[ "$(id -u)" -ne 0 ]]; then
  SUDO=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
# A fresh machine has empty package lists: update them before the first install.
"${SUDO[@]}" apt-get update -q
"${SUDO[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
