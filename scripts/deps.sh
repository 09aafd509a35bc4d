#!/usr/bin/env bash
# Installs the Debian packages granstokes needs, skipping those present.
# Runs `apt-get update` once, only when something is missing. Extra package
# names on the command line are added (`make bench-peers` adds python3-venv).
set -euo pipefail
packages=(libsundials-dev libclang-dev libsuitesparse-dev valgrind fonts-dejavu-core "$@")
missing=()
for p in "${packages[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done
if [ ${#missing[@]} -eq 0 ]; then
    echo "deps: all present (${packages[*]})"
    exit 0
fi
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
echo "deps: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
echo "deps: installed ${missing[*]}"
