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
  libmodbus-dev        # io.modbus: Modbus TCP to devices
  libzip-dev           # fdi fmu writes FMUs, the fmu block unpacks them
  libxml2-dev          # the fmu block: an FMU's modelDescription.xml
  python3-venv         # the venv of the tests' independent checkers (below)
  slurm-wlm            # test_slurm: fdi mc --shard as a Slurm array job and a merge (munge comes with it)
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

if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The tests' independent checkers from PyPI, in a venv under build/ (never system-wide), made by
# whoever runs this (make runs it as the user who builds): pymodbus, the Modbus TCP device and
# client of tests/modbus_device.py (test_modbus); FMPy, whose wheel has the FMI 2.0 headers the
# FMU's FMI side is compiled with, and which validates and simulates the FMUs in test_fmu.
cd "$(dirname "$0")/.."
venv=build/venv
want_pymodbus=3.6.9
want_fmpy=0.3.32
if ! "$venv/bin/python" -c "import sys, pymodbus, fmpy
sys.exit(pymodbus.__version__ != '$want_pymodbus' or fmpy.__version__ != '$want_fmpy')" 2>/dev/null; then
  echo "install-deps: pymodbus $want_pymodbus and FMPy $want_fmpy into $venv"
  mkdir -p build
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --disable-pip-version-check "pymodbus==$want_pymodbus" \
    "fmpy==$want_fmpy"
fi
