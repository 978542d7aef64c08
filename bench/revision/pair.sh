#!/bin/sh
# SPDX-License-Identifier: MIT
# Times a revision against the working tree in one process (bench/README.md, "Method").
# Usage: bench/revision/pair.sh REVISION [FILTER [PAIRS]]
#   REVISION  a commit whose include/ is the baseline, e.g. main or 031eb85
#   FILTER    a substring of the case names (phase/Lms, tick/, ...); all by default
#   PAIRS     chunk pairs per phase case (a tenth of that for a tick case); 3000
# NOW=REVISION in the environment times that revision's include/ instead of
# the working tree's (two commits, e.g. a variant kept with `git stash create`).
# Needs git, a C++17 compiler (CXX, default c++) and Eigen 3.4 (EIGEN, default
# /usr/include/eigen3). Builds in ${TMPDIR:-/tmp}/hurdle-revision-pair.
set -eu
rev=$1
filter=${2:-}
pairs=${3:-3000}
root=$(git rev-parse --show-toplevel)
work=${TMPDIR:-/tmp}/hurdle-revision-pair
rm -rf "$work"
mkdir -p "$work/include"
git -C "$root" archive "$rev" include | tar -x -C "$work"
now_include=$root/include
if [ -n "${NOW:-}" ]; then
  mkdir -p "$work/now"
  git -C "$root" archive "$NOW" include | tar -x -C "$work/now"
  now_include=$work/now/include
fi
mv "$work/include/hurdle" "$work/include/hurdle_before"
# The revision's namespace, include paths and macros get their own names, so
# both versions link into one binary.
find "$work/include/hurdle_before" -type f -exec sed -i -E \
  -e 's/namespace hurdle\b/namespace hurdle_before/g' -e 's/\bhurdle::/hurdle_before::/g' \
  -e 's#"hurdle/#"hurdle_before/#g' -e 's#<hurdle/#<hurdle_before/#g' -e 's/\bHURDLE_/HURDLE_BEFORE_/g' {} +
${CXX:-c++} -std=c++17 -O3 -DNDEBUG -I"$now_include" -I"$work/include" -I"${EIGEN:-/usr/include/eigen3}" \
  "$root/bench/revision/pair.cpp" -o "$work/pair"
if [ -n "${NOW:-}" ]; then
  echo "before: $(git -C "$root" rev-parse --short "$rev"), now: $(git -C "$root" rev-parse --short "$NOW")"
else
  echo "before: $(git -C "$root" rev-parse --short "$rev"), now: the working tree of $(git -C "$root" rev-parse --short HEAD)"
fi
"$work/pair" "$filter" "$pairs"
