#!/usr/bin/env bash
# Installs the Debian packages the build and the tests need. The README and .ci/run both call
# this script, so the list lives in one place. Run as root (or with sudo).
set -euo pipefail

packages=(
  build-essential pkg-config
  libconfig-dev        # config-file parser
  libcmocka-dev        # unit tests
  libsundials-dev      # CVODE plant integration
  liblcm-dev liblcm-bin libglib2.0-dev   # LCM messages; lcm.pc needs glib
  libsodium-dev        # live runs: message authentication (keyed BLAKE2b), key files
  liblcm-java          # lcm-spy and the Java bindings of the message types
  libjchart2d-java     # lcm-spy's plots (make spy)
  openjdk-17-jdk-headless   # javac for the types' jar, java for lcm-spy (liblcm-java needs no JVM)
  python3 python3-numpy python3-scipy python3-matplotlib   # lq_design.py, plot_csv.py
  libfuzzylite-dev     # make bench: the Mamdani box against fuzzylite
  liblapacke-dev       # fdi identify: decompositions for clustering and least squares (offline only)
  valgrind clang-format
  help2man             # the man page, from fdi's help texts
)
# `make fuzz` only (libFuzzer comes with clang): scripts/install-deps.sh --fuzz
if [ "${1:-}" = "--fuzz" ]; then
  packages+=(clang-14 libclang-rt-14-dev libfuzzer-14-dev)
fi

if [ "$(id -u)" -ne 0 ]; then
  SUDO=sudo
else
  SUDO=
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  : # all present: nothing to do
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
