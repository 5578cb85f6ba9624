#!/usr/bin/env bash
# The GPU profile: one prepared run of `bounce bench --speed` (per pass, validation
# off) on default and bunny at 1920×1080 and 1024×768, for a machine with a discrete GPU.
# The project never depends on one: the `device` tool lends a GPU machine to some sessions
# only, and that machine reaches nothing outside it (no crates.io, no ../shared), so
# everything it needs travels from here.
#
#   bash scripts/gpu_profile.sh pack        # here, after `cargo build --release`:
#       copies the binary, the bunny model and the Vulkan loader's .deb into .gpu/
#       (git-ignored; about 17 MiB)
#   bash scripts/gpu_profile.sh run DIR     # there (device run, carry [".gpu"]):
#       unpacks the loader, prints the device, writes DIR/speed-1080p.md,
#       DIR/speed-768.md and DIR/vulkan.txt
#
# The device call, in one command: `bash scripts/gpu_profile.sh run $OUT` with
# carry [".gpu"], timeout_s 540. SIZES, FRAMES and ROUNDS override the defaults (a
# check on lavapipe: SIZES=96x96 FRAMES=1 ROUNDS=1 bash scripts/gpu_profile.sh run /tmp/gp).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
pack=$root/.gpu
case "${1:-}" in
pack)
  bin=$root/target/release/bounce
  [ -x "$bin" ] || { echo "gpu_profile: no $bin (run cargo build --release first)" >&2; exit 1; }
  assets=$root/../shared/assets
  [ -d "$assets/stanford-bunny" ] || { echo "gpu_profile: no $assets/stanford-bunny" >&2; exit 1; }
  rm -rf "$pack" && mkdir -p "$pack/assets" "$pack/deb" /tmp/gpu-apt/partial
  cp "$bin" "$pack/bounce"
  cp -r "$assets/stanford-bunny" "$pack/assets/"
  # The loader (libvulkan1) for x86-64, as the device notes advise: the machine may lack it.
  o='-oAPT::Architecture=amd64 -oAPT::Architectures=amd64 -oDir::State::Lists=/tmp/gpu-apt'
  # shellcheck disable=SC2086
  apt-get $o update -qq && (cd "$pack/deb" && apt-get $o download -qq libvulkan1)
  du -sh "$pack"
  ;;
run)
  out=${2:?usage: gpu_profile.sh run DIR}
  mkdir -p "$out"
  [ -x "$pack/bounce" ] || { echo "gpu_profile: no $pack/bounce (run 'pack' first and carry .gpu)" >&2; exit 1; }
  # (grep reads all of it: with pipefail, -q would let ldconfig die of SIGPIPE.)
  if ! ldconfig -p | grep libvulkan.so.1 >/dev/null; then
    for f in "$pack"/deb/*.deb; do dpkg -x "$f" /; done
    ldconfig
  fi
  # The NVIDIA driver's ICD where the device notes found it, if the loader finds none.
  icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  [ -f "$icd" ] && [ -z "${VK_DRIVER_FILES:-}" ] && export VK_DRIVER_FILES=$icd
  unset BOUNCE_VALIDATION BOUNCE_CHECK_FINITE
  (nvidia-smi --query-gpu=name,driver_version --format=csv 2>&1 || true) >"$out/vulkan.txt"
  "$pack/bounce" devices >>"$out/vulkan.txt" 2>&1 || true
  cat "$out/vulkan.txt"
  frames=${FRAMES:-20}
  rounds=${ROUNDS:-3}
  for size in ${SIZES:-1920x1080 1024x768}; do
    w=${size%x*}; h=${size#*x}
    name=$size; [ "$size" = 1920x1080 ] && name=1080p; [ "$size" = 1024x768 ] && name=768
    "$pack/bounce" bench --speed --scenes default,bunny --assets "$pack/assets" \
      --width "$w" --height "$h" --frames "$frames" --rounds "$rounds" --out "$out/speed-$name" >&2
    cp "$out/speed-$name/speed.md" "$out/speed-$name.md"
  done
  ;;
*)
  sed -n 2,17p "$0" >&2
  exit 2
  ;;
esac
