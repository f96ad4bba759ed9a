#!/usr/bin/env bash
# Installs the Debian 12 packages Rayfold builds and tests with. Idempotent: when every
# package is already there it prints nothing and touches nothing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-tools glslang-tools
  libembree-dev libglm-dev libopenexr-dev libdraco-dev libtinygltf-dev nlohmann-json3-dev
  libstb-dev libgtest-dev libglfw3-dev libcli11-dev libspdlog-dev libzstd-dev libxxhash-dev
  libtbb-dev libeigen3-dev libfmt-dev libopenjp2-7-dev
  xvfb xauth  # the window test runs rayfold-play on a virtual X server (xvfb-run needs xauth)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "setup: installing ${missing[*]}"
sudo_cmd=()
[ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
