#!/usr/bin/env bash
# Every test natmo has, with the gates CI enforces. Run from anywhere:
#   ./scripts/test-all.sh
# It creates .venv (the pinned packages the Python tests run, and the client package of
# clients/python) on first use.
set -euo pipefail
cd "$(dirname "$0")/.."

# Each step prints the seconds since the script started, so a slow CI log
# shows where its time went.
step() { printf '\n==> [%4ds] %s\n' "$SECONDS" "$*" >&2; }

step "Python venv for the tests (.venv: tests/python/requirements.txt, then ./clients/python)"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
# pip is quick when everything is installed already.
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
# The client package, installed (not imported from the tree), and rebuilt only when one of
# its files changed: .venv/.natmo-client holds the hash of the files last installed. The
# build backend (setuptools) is in the requirements, so the build fetches nothing.
client_hash=$(cd clients/python && find pyproject.toml README.md src -type f \
  ! -name '*.pyc' ! -path '*.egg-info*' | LC_ALL=C sort | xargs sha256sum | sha256sum)
if [ "$(cat .venv/.natmo-client 2>/dev/null)" != "$client_hash" ] \
  || ! .venv/bin/python -c 'import natmo_client' 2>/dev/null; then
  rm -rf clients/python/build clients/python/src/natmo_client.egg-info
  .venv/bin/python -m pip install --quiet --disable-pip-version-check --no-build-isolation \
    ./clients/python
  rm -rf clients/python/build clients/python/src/natmo_client.egg-info
  printf '%s\n' "$client_hash" > .venv/.natmo-client
fi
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
