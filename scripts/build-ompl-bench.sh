#!/usr/bin/env bash
# Build the OMPL side of `natmo bench rrt`: benches/ompl/rrt_connect_circles.cpp against the
# system OMPL (Debian: apt-get install libompl-dev), into target/ompl/rrt_connect_circles.
#   ./scripts/build-ompl-bench.sh [OUTPUT]
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/ompl/rrt_connect_circles}"
if ! pkg-config --exists ompl; then
  echo "build-ompl-bench: pkg-config finds no ompl (install libompl-dev)" >&2
  exit 2
fi
mkdir -p "$(dirname "$out")"
# Link libompl alone: the program uses no Boost library itself, and Debian's ompl.pc names
# Boost's unversioned .so files (from the -dev packages, often absent) and a bogus -L flag.
# shellcheck disable=SC2046  # pkg-config output is a list of words
g++ -O2 -DNDEBUG $(pkg-config --cflags ompl) -std=c++17 \
  benches/ompl/rrt_connect_circles.cpp -o "$out" -lompl -lpthread
echo "$out (OMPL $(pkg-config --modversion ompl))"
