#!/usr/bin/env bash
# Quick start, step 2: install, build and run every test — the Release suite, the README
# check (scripts/readme_check.py), then the same suite built with AddressSanitizer +
# UndefinedBehaviorSanitizer.
#   scripts/test.sh            both
#   SEQALLOC_SKIP_SANITIZE=1 scripts/test.sh   Release suite only
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
echo "== Release test suite"
ctest --test-dir build --output-on-failure -j2
echo "== README check: the quick start, the tour and the docs' typed commands in a fresh clone"
python3 scripts/readme_check.py build
if [ "${SEQALLOC_SKIP_SANITIZE:-0}" != "1" ]; then
  echo "== ASan + UBSan test suite (build-asan/)"
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSEQALLOC_SANITIZE=ON -DSEQALLOC_BUILD_BENCH=OFF >/dev/null
  cmake --build build-asan -j"$(nproc)"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j2
fi
