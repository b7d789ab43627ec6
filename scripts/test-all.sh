#!/usr/bin/env bash
# Every test natmo has, with the gates CI enforces. Run from anywhere:
#   ./scripts/test-all.sh
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*" >&2; }

step "cargo fmt --check"
cargo fmt --check

step "cargo clippy --all-targets -- -D warnings"
cargo clippy --release --all-targets -- -D warnings

step "cargo test (release: the census and simulation tests are numerically heavy)"
cargo test --release

step "cargo doc"
RUSTDOCFLAGS="-D warnings" cargo doc --release --no-deps

step "all gates passed"
