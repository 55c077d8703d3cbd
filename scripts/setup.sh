#!/usr/bin/env bash
# Installs every Debian package seqalloc needs to build, test and draw figures.
# Idempotent: skips apt entirely when everything is already there.
#   scripts/setup.sh [slurm]
set -euo pipefail
PKGS=(
  build-essential cmake pkg-config git
  libboost-graph-dev libboost-program-options-dev libboost-filesystem-dev
  libeigen3-dev libsqlite3-dev libsqlitecpp-dev sqlite3 libssl-dev
  libfmt-dev libspdlog-dev nlohmann-json3-dev catch2 libbenchmark-dev
  gnuplot-nox openmpi-bin libopenmpi-dev clang-format
  python3 python3-dev pybind11-dev python3-pybind11 python3-numpy python3-pandas python3-pytest
  python3-cloudpickle python3-typing-extensions
)
# Optional lists, by name: `scripts/setup.sh slurm` also installs what scripts/slurm_check.sh
# runs (a one-node Slurm: slurm-wlm, munge). Neither the build nor scripts/test.sh needs them.
OPTIONAL_SLURM=(slurm-wlm munge)
for list in "$@"; do
  case "$list" in
    slurm) PKGS+=("${OPTIONAL_SLURM[@]}") ;;
    *) echo "setup: unknown optional list '$list' (known: slurm)"; exit 2 ;;
  esac
done
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PKGS[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done"
