#!/usr/bin/env bash
# The README's test command: installs every dependency, configures, builds and
# runs every test. `.ci/run` runs exactly this.
#   ./deploy/test.sh              release build (RelWithDebInfo) in build/
#   ./deploy/test.sh --sanitize   the same under ASan + UBSan in build-asan/
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=build
extra=()
if [ "${1:-}" = "--sanitize" ]; then
  build_dir=build-asan
  extra=(-DSIGHTLINE_SANITIZE=address,undefined -DSIGHTLINE_BUILD_BENCH=OFF)
fi

./deploy/install-deps.sh

echo "== format check"
./deploy/check-format.sh

jobs=$(nproc 2>/dev/null || echo 2)
echo "== configure ($build_dir)"
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "${extra[@]}"
echo "== build"
cmake --build "$build_dir" -j "$jobs"
echo "== test"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" --timeout 600
echo "== all tests passed ($build_dir)"
