#!/usr/bin/env bash
# Installs the Debian packages presight needs to build, test and run, and nothing else, and the
# pinned charting scripts of web/package.json through npm. Idempotent, and a fast no-op when everything
# is present. Needs root (or sudo) only to install packages.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  # toolchain
  g++ cmake ninja-build ccache pkgconf git clang-format clang-tidy
  # libraries (docs/architecture.md says why each)
  libeigen3-dev libopencv-dev libspdlog-dev libfmt-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  liborocos-kdl-dev libceres-dev libembree-dev libassimp-dev
  cyclonedds-dev cyclonedds-tools libsqlite3-dev libjpeg62-turbo-dev
  # DDS Security: certificates and signed documents (`presight security init`)
  openssl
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

# Node.js and npm carry the report's charting scripts (web/package.json); a machine that has them
# (from Debian or elsewhere) keeps its own.
if ! command -v npm >/dev/null 2>&1; then
  missing+=(nodejs npm)
fi

if ((${#missing[@]} > 0)); then
  echo "presight setup: installing ${missing[*]}" >&2
  SUDO=()
  if [[ "$(id -u)" -ne 0 ]]; then
    SUDO=(sudo)
  fi
  export DEBIAN_FRONTEND=noninteractive
  # A fresh machine has empty package lists: update them before the first install.
  "${SUDO[@]}" apt-get update -q
  "${SUDO[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# The charting library for the HTML reports (Vega-Lite), pinned by web/package-lock.json.
if [[ ! -f web/node_modules/.package-lock.json || web/package-lock.json -nt web/node_modules/.package-lock.json ]]; then
  echo "presight setup: installing web/ packages (npm ci)" >&2
  npm ci --prefix web --no-audit --no-fund --loglevel=error >&2
fi
