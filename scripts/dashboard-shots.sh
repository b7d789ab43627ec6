#!/usr/bin/env bash
# The viewer test of natmo's dashboards: a recording of every scene kind opened with its
# committed dashboards/{kind}.rbl in Rerun's web viewer, in headless Chromium, screenshotted
# into OUT_DIR, and every view on screen checked for data (tests/viewer/dashboard_shots.py).
#
#   ./scripts/dashboard-shots.sh [OUT_DIR [KIND ...]]     (default OUT_DIR: target/dashboard-shots)
#
# Opt-in, and minutes long: `NATMO_VIEWER_TEST=1 cargo test --release --test it
# viz_python::the_dashboards_show_data` runs it. Needs the test venv (.venv, or NATMO_PYTHON:
# rerun-sdk==0.36.3 with its Pillow), node and npm, and Debian's chromium (installed with apt-get
# when missing and run as root). playwright-core is installed with npm into
# ${XDG_CACHE_HOME:-~/.cache}/natmo-viewer-test on first use. natmo is NATMO_BIN, else
# target/release/natmo (built by `cargo build --release` when missing). Everything listens on
# 127.0.0.1 only.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/dashboard-shots}
shift || true

py=${NATMO_PYTHON:-$PWD/.venv/bin/python}
[[ -x $py ]] || { echo "dashboard-shots: $py is missing (./scripts/test-all.sh creates .venv)" >&2; exit 2; }
rerun=$(dirname "$py")/rerun
[[ -x $rerun ]] || { echo "dashboard-shots: $rerun is missing (pip install rerun-sdk==0.36.3)" >&2; exit 2; }
command -v node >/dev/null && command -v npm >/dev/null \
  || { echo "dashboard-shots: node and npm are needed (apt-get install nodejs npm)" >&2; exit 2; }

chromium=$(command -v chromium || true)
if [[ -z $chromium ]]; then
  if [[ $(id -u) == 0 ]] && command -v apt-get >/dev/null; then
    apt-get install -y -q chromium >/dev/null || { apt-get update -q >/dev/null && apt-get install -y -q chromium >/dev/null; }
    chromium=$(command -v chromium)
  else
    echo "dashboard-shots: Debian's chromium is needed (apt-get install chromium)" >&2
    exit 2
  fi
fi

cache=${XDG_CACHE_HOME:-$HOME/.cache}/natmo-viewer-test
if [[ ! -d $cache/node_modules/playwright-core ]]; then
  mkdir -p "$cache"
  (cd "$cache" && npm install --silent --no-audit --no-fund --prefix . playwright-core@1.66.1 >/dev/null)
fi

natmo=${NATMO_BIN:-target/release/natmo}
if [[ ! -x $natmo ]]; then
  cargo build --release --quiet
fi

mkdir -p "$out"
export RERUN_ANALYTICS=off
exec "$py" tests/viewer/dashboard_shots.py --natmo "$natmo" --rerun "$rerun" --chromium "$chromium" \
  --node-modules "$cache/node_modules" --out "$out" "$@"
