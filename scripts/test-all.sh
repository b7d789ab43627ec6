#!/usr/bin/env bash
# Every test natmo has, with the gates CI enforces. Run from anywhere:
#   ./scripts/test-all.sh
# It creates .venv (the pinned Python clients the bus tests run) on first use.
set -euo pipefail
cd "$(dirname "$0")/.."

# Each step prints the seconds since the script started, so a slow CI log
# shows where its time went.
step() { printf '\n==> [%4ds] %s\n' "$SECONDS" "$*" >&2; }

step "Python venv for the client tests (.venv, pinned: examples/python/requirements.txt)"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
# pip is quick when everything is installed already.
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r examples/python/requirements.txt
export NATMO_PYTHON="$PWD/.venv/bin/python"

step "cargo fmt --check"
cargo fmt --check

step "cargo clippy --all-targets -- -D warnings"
cargo clippy --release --all-targets -- -D warnings

step "cargo test (release: the census and simulation tests are numerically heavy)"
cargo test --release

step "cargo doc"
RUSTDOCFLAGS="-D warnings" cargo doc --release --no-deps

step "all gates passed"
