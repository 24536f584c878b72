#!/usr/bin/env bash
# Set everything up (scripts/setup.sh), check the style (scripts/lint.sh), then run the C++ tests
# (ctest) and the Python tests (pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh

echo "[test] style: ruff, clang-format"
bash scripts/lint.sh

echo "[test] C++: configure, build, ctest"
# The bench tool is built too (not run), so that it keeps compiling.
cmake -S . -B build/ctest -G Ninja -DCMAKE_BUILD_TYPE=Release -DGRIDNAV_BUILD_TESTS=ON -DGRIDNAV_BUILD_BENCH=ON \
  -DGRIDNAV_BUILD_PYTHON=OFF >/dev/null
cmake --build build/ctest --parallel 2
# The AVX2 kernels must not leak weak or extra external symbols into baseline code.
bash scripts/check-simd-symbols.sh build/ctest/cpp/libgridnav_core.a
(cd build/ctest && ctest --output-on-failure --parallel 2 --timeout 300)

echo "[test] Python: pytest"
# pytest exits 5 when it collected no tests: that is a failure here too.
set +e
.venv/bin/python -m pytest tests -q -p no:cacheprovider
status=$?
set -e
if [ "$status" -eq 5 ]; then echo "[test] pytest collected no tests" >&2; exit 1; fi
exit "$status"
