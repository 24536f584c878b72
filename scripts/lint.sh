#!/usr/bin/env bash
# Style checks, a few seconds: ruff on the Python code ([tool.ruff] in pyproject.toml) and
# clang-format on the C++ code (.clang-format). scripts/setup.sh installs both.
# Fix what they report with:  .venv/bin/ruff check --fix .  and  bash scripts/lint.sh --fix
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t cxx < <(git ls-files 'cpp/*.hpp' 'cpp/*.cpp' 'cpp/*.inl' 'bindings/*.cpp' 'bindings/*.hpp' 'bench/*.cpp')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${cxx[@]}"
  .venv/bin/ruff check --fix .
  exit 0
fi
echo "[lint] ruff"
.venv/bin/ruff check --quiet .
echo "[lint] clang-format (${#cxx[@]} files)"
clang-format --dry-run --Werror "${cxx[@]}"
