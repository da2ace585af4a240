#!/usr/bin/env bash
# Installs formsim into a scratch prefix and builds + runs the examples
# against it with find_package(formsim): proves the exported package works,
# that formsim::formation links on its own (examples/formation_only), and
# that formsim::follower steers a robot MRPT drives (examples/mrpt_follower).
set -euo pipefail
build_dir=$1
src_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/prefix" >/dev/null
cmake -S "$src_dir/examples/formation_only" -B "$work/build" \
  -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/build" -j2 >/dev/null
"$work/build/formation_only"
# Only the formation and core archives may be linked in.
if ldd "$work/build/formation_only" | grep -qi mrpt; then
  echo "formation_only links MRPT: the formation library must not" >&2
  exit 1
fi

# The follower component on MRPT's own vehicle simulator, through
# CRobot2NavInterface; it exits non-zero unless the follower settles.
cmake -S "$src_dir/examples/mrpt_follower" -B "$work/build_follower" \
  -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/build_follower" -j2 >/dev/null
"$work/build_follower/mrpt_follower"
# The shipped navigator config is installed where formsim::nav looks.
test -f "$work/prefix/share/formsim/reactive_nav_burger.ini"
