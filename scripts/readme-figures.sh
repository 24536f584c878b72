#!/usr/bin/env bash
# Regenerate the figures the README shows (docs/figures/) from fresh runs, so that each one is what
# the commands in the README produce today:
#   the demo (both paper experiments, the fix-aided harbour run, the rate maps) and the lawnmower
#   survey (`gridnav simulate lawnmower --seed 1`).
# docs/figures/modules_survey.png comes from `python bench/bench_modules.py --figure ...` (about 20
# minutes on 2 cores); pass --with-modules to regenerate it too.
# Usage: bash scripts/readme-figures.sh [--with-modules]   (after scripts/setup.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
gridnav=(.venv/bin/python -m gridnav.cli)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"${gridnav[@]}" demo -o "$work/demo" -q
"${gridnav[@]}" simulate lawnmower -o "$work/lawnmower" --seed 1 -q

figures=docs/figures
cp "$work/demo/circle/circle_trajectories.png" "$work/demo/circle/circle_errors.png" \
   "$work/demo/circle/circle_activity.png" "$figures/"
cp "$work/demo/rectangle_waves/rectangle_waves_trajectories.png" \
   "$work/demo/rectangle_waves/rectangle_waves_errors.png" "$figures/"
cp "$work/demo/harbour_gnss/harbour_gnss_fusion.png" "$work/demo/harbour_gnss/harbour_gnss_errors.png" "$figures/"
cp "$work/demo/ratemaps/circle_ratemaps.png" "$work/demo/ratemaps/survey_ratemaps.png" \
   "$work/demo/ratemaps/modules_ratemaps.png" "$figures/"
cp "$work/lawnmower/lawnmower_trajectories.png" "$work/lawnmower/lawnmower_errors.png" "$figures/"
if [ "${1:-}" = "--with-modules" ]; then
  .venv/bin/python bench/bench_modules.py --figure "$figures/modules_survey.png"
fi
echo "[readme-figures] docs/figures/ regenerated; the README's tables: $work/demo/report.md (removed on exit)"
