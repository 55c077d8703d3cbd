#!/usr/bin/env bash
# Quick start, step 2: install, build and run every test — the Release suite, the README
# check (scripts/readme_check.py), then the same suite built with AddressSanitizer +
# UndefinedBehaviorSanitizer.
#   scripts/test.sh            both
#   SEQALLOC_SKIP_SANITIZE=1 scripts/test.sh   Release suite only
#   SEQALLOC_SKIP_SLURM=1 scripts/test.sh      without the one-node Slurm check
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
echo "== Release test suite"
ctest --test-dir build --output-on-failure -j2
echo "== README check: the quick start, the tour and the docs' typed commands in a fresh clone"
python3 scripts/readme_check.py build
# The generated Slurm scripts on a real one-node Slurm (~20 s) where slurm-wlm and munge are
# installed (scripts/setup.sh slurm) and we are root; else skipped: run it before each release.
if [ "${SEQALLOC_SKIP_SLURM:-0}" != "1" ] && [ "$(id -u)" -eq 0 ] && command -v slurmctld >/dev/null &&
  command -v munged >/dev/null; then
  echo "== Slurm check (scripts/slurm_check.sh)"
  bash scripts/slurm_check.sh build
else
  echo "== Slurm check skipped (needs root and scripts/setup.sh slurm; run it before each release)"
fi
if [ "${SEQALLOC_SKIP_SANITIZE:-0}" != "1" ]; then
  echo "== ASan + UBSan test suite (build-asan/)"
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSEQALLOC_SANITIZE=ON -DSEQALLOC_BUILD_BENCH=OFF >/dev/null
  cmake --build build-asan -j"$(nproc)"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j2
fi
