#!/usr/bin/env bash
# Installs the Debian packages bounce needs (Vulkan loader, lavapipe, validation layers,
# glslang for build.rs, Xvfb for the windowed tests, GNU time for the peak-memory tests)
# when any is missing. Run as root on Debian 12; does nothing when everything is present.
set -euo pipefail
pkgs=(mesa-vulkan-drivers libvulkan1 libvulkan-dev vulkan-validationlayers vulkan-tools
      glslang-tools spirv-tools xvfb time)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
