#!/usr/bin/env bash
# Mesa 25's lavapipe unpacked beside the system's Mesa, not installed: the second
# llvmpipe the Dawn test (tests/suite/webgpu.rs) and the driver comparisons in
# docs/measurements.md use. Debian 12's own Mesa (22.3.6) stays what every other
# program gets.
#
#   scripts/mesa25.sh [DIR]     (default: target/mesa25)
#
# Adds bookworm-backports to apt if no source names it (same mirror and key as
# the machine's Debian source), downloads mesa-vulkan-drivers, libdrm2 and
# libdrm-amdgpu1 from it, unpacks them into DIR/root, and writes DIR/lvp25.json
# pointing at the unpacked driver. Prints the two variables that select it:
#   VK_ICD_FILENAMES=DIR/lvp25.json LD_LIBRARY_PATH=DIR/root/usr/lib/x86_64-linux-gnu
# Running it again with DIR already filled does nothing.
set -euo pipefail
dir="$(realpath -m "${1:-target/mesa25}")"
lib="$dir/root/usr/lib/x86_64-linux-gnu"
icd="$dir/lvp25.json"
if [ -f "$icd" ] && [ -f "$lib/libvulkan_lvp.so" ]; then
    echo "VK_ICD_FILENAMES=$icd LD_LIBRARY_PATH=$lib"
    exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
if ! grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/; then
    src=/etc/apt/sources.list.d/debian.sources
    uri="$(awk '/^URIs:/ && /debian$/ {print $2; exit}' "$src" 2>/dev/null || true)"
    key="$(awk '/^Signed-By:/ {print $2; exit}' "$src" 2>/dev/null || true)"
    uri="${uri:-http://deb.debian.org/debian}"
    key="${key:-/usr/share/keyrings/debian-archive-keyring.gpg}"
    printf 'Types: deb\nURIs: %s\nSuites: bookworm-backports\nComponents: main\nSigned-By: %s\n' \
        "$uri" "$key" | $SUDO tee /etc/apt/sources.list.d/bookworm-backports.sources >/dev/null
    $SUDO apt-get update -qq
fi
mkdir -p "$dir/debs" "$dir/root"
(cd "$dir/debs" && apt-get download -qq -o APT::Sandbox::User=root \
    mesa-vulkan-drivers/bookworm-backports libdrm2/bookworm-backports \
    libdrm-amdgpu1/bookworm-backports)
for deb in "$dir"/debs/*.deb; do
    dpkg -x "$deb" "$dir/root"
done
json="$(ls "$dir"/root/usr/share/vulkan/icd.d/lvp_icd*.json | head -n 1)"
sed "s#\"library_path\": *\"[^\"]*\"#\"library_path\": \"$lib/libvulkan_lvp.so\"#" "$json" >"$icd"
echo "VK_ICD_FILENAMES=$icd LD_LIBRARY_PATH=$lib"
