#!/usr/bin/env bash
# Install the h1 extra: Cyclone DDS 0.10.2 (the line the H1 runs) for the current python.
#
# The cyclonedds 0.10.2 package has no wheel for recent Pythons and builds against the C
# library; Debian ships that library (cyclonedds-dev 0.10.2) under a multiarch lib folder,
# which the package's build does not search. So: install the Debian packages, make a small
# prefix of links (include, bin, lib) that the build accepts as CYCLONEDDS_HOME, and build.
# The prefix must stay where it is: the built package loads libddsc through it.
#
#   bash rhino_bt/backends/h1_dds/install.sh [PREFIX]     (default PREFIX: $VIRTUAL_ENV/cyclonedds or ~/.local/cyclonedds)
#
# Needs root (or sudo) for apt-get. Exits non-zero when something fails.
set -euo pipefail
cd "$(dirname "$0")/../../.."

prefix="${1:-${VIRTUAL_ENV:-$HOME/.local}/cyclonedds}"
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
if ! dpkg -s cyclonedds-dev >/dev/null 2>&1; then
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq cyclonedds-dev >/dev/null
fi
lib="$(dirname "$(ls /usr/lib/*/libddsc.so /usr/lib/libddsc.so 2>/dev/null | head -n 1)")"
[ -n "$lib" ] && [ -e "$lib/libddsc.so" ] || { echo "install.sh: libddsc.so not found after apt-get" >&2; exit 1; }
mkdir -p "$prefix/lib/cmake"
ln -sfn /usr/include "$prefix/include"
ln -sfn /usr/bin "$prefix/bin"
for f in "$lib"/libddsc.so* "$lib"/libcycloneddsidl.so*; do ln -sf "$f" "$prefix/lib/"; done
ln -sfn "$lib/cmake/CycloneDDS" "$prefix/lib/cmake/CycloneDDS"
multiarch="$(basename "$lib")"
CYCLONEDDS_HOME="$prefix" CFLAGS="-I/usr/include/$multiarch" python -m pip install --quiet "cyclonedds==0.10.2"
python -c "import cyclonedds.domain; print('cyclonedds 0.10.2 ready (C library:', '$lib', ')')"
