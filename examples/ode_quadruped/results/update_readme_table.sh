#!/bin/sh
# Regenerates the results table of examples/ode_quadruped/README.md (between
# its "results-table" markers) from the campaigns' summary.json files with
# `hurdle_quadruped sweep table`. Usage: results/update_readme_table.sh BINARY
set -eu
bin=${1:?usage: $0 path/to/hurdle_quadruped}
here=$(cd "$(dirname "$0")" && pwd)
readme="$here/../README.md"
# The campaigns the table shows, newest configuration first.
campaigns="obstacle-14cm/lms-20-seeds obstacle-14cm/wide-20-seeds obstacle-14cm/aibo-10-seeds obstacle-14cm/newton-10-seeds
obstacle-14cm/nlms-10-seeds obstacle-14cm/rls-10-seeds obstacle-14cm/confidence-gain-10-seeds obstacle-14cm/detection-10-seeds
obstacle-14cm/learn-two-10-seeds obstacle-14cm/learn-shift-10-seeds obstacle-14cm/learn-many-7-10-seeds
obstacle-14cm/learn-many-7-no-learning-10-seeds obstacle-14cm/learn-many-14-10-seeds obstacle-14cm/learn-many-14-no-learning-10-seeds
band-screen/lms-5-seeds band-screen/lms-seeds-6-20 band-screen/wide-20-seeds band-screen/aibo-5-seeds band-screen/aibo-seeds-6-10
band-screen/newton-10-seeds band-screen/nlms-10-seeds band-screen/rls-10-seeds band-screen/confidence-gain-10-seeds
band-screen/detection-5-seeds band-screen/detection-seeds-6-10 band-screen/learn-two-10-seeds band-screen/learn-shift-10-seeds
learn-many-7-band-10-seeds learn-many-7-band-no-learning-10-seeds learn-many-14-band-10-seeds learn-many-14-band-no-learning-10-seeds
arming-hysteresis-20-seeds arming-hysteresis-wide-20-seeds arming-hysteresis-aibo-10-seeds arming-hysteresis-newton-10-seeds
arming-hysteresis-nlms-10-seeds arming-hysteresis-rls-10-seeds arming-hysteresis-confidence-gain-10-seeds arming-hysteresis-detection-10-seeds
arming-hysteresis-learn-two-10-seeds arming-hysteresis-learn-shift-10-seeds
effective-strides-seeds-1-5 effective-strides-seeds-6-20 effective-strides-wide-20-seeds aibo-effective-strides-10-seeds
effective-strides-newton-10-seeds effective-strides-nlms-10-seeds effective-strides-rls-10-seeds
effective-strides-confidence-gain-10-seeds effective-strides-odometry-detection-10-seeds effective-strides-detection-10-seeds effective-strides-learn-two-10-seeds
effective-strides-learn-shift-10-seeds learn-fixed-lift-off-seeds-1-5 learn-fixed-lift-off-seeds-6-20 learn-fixed-lift-off-wide-20-seeds detection-lift-off-10-seeds
learn-fixed-lift-off-newton-10-seeds learn-fixed-lift-off-nlms-10-seeds learn-fixed-lift-off-rls-10-seeds
learn-fixed-lift-off-confidence-gain-hold-10-seeds learn-two-lift-off-10-seeds learn-shift-lift-off-10-seeds
learn-many-7-lift-off-10-seeds learn-many-14-lift-off-10-seeds gait-switch-gait-change-10-seeds noise-gait-change-10-seeds noise-rate-restart-only-10-seeds noise-dissertation-10-seeds noise-70-10-seeds aibo-learn-fixed-10-seeds aibo-learn-fixed-10-seeds-no-learning
aibo-learn-fixed-reflex-0.8 aibo-learn-fixed-reflex-0.8-no-learning
learn-fixed-solver-20-20-seeds learn-fixed-newton-10-seeds learn-fixed-nlms-10-seeds
learn-fixed-rls-10-seeds learn-fixed-confidence-gain-10-seeds detection-tracker-20-seeds learn-fixed-wide-20-seeds
learn-two-10-seeds learn-shift-10-seeds gait-switch-10-seeds learn-many-7-10-seeds
learn-many-7-no-learning-10-seeds learn-many-14-10-seeds learn-many-14-no-learning-10-seeds
learn-fixed-solver-40-20-seeds aibo-learn-fixed-perturbed"
dirs=
for c in $campaigns; do [ -f "$here/$c/summary.json" ] && dirs="$dirs $c"; done
table=$(cd "$here" && "$bin" sweep table $dirs)
tmp=$(mktemp "$readme.XXXXXX")
awk -v table="$table" '
  /<!-- results-table:begin -->/ { print; print table; skip = 1; next }
  /<!-- results-table:end -->/ { skip = 0 }
  !skip { print }' "$readme" > "$tmp"
grep -q "results-table:end" "$tmp" || { rm -f "$tmp"; echo "$readme: no results-table markers" >&2; exit 1; }
mv "$tmp" "$readme"
