#!/usr/bin/env bash
# Fuzz one target with libFuzzer (nightly; `cargo install cargo-fuzz` once):
#   fuzz/run.sh TARGET [SECONDS]        e.g. fuzz/run.sh payload 600
# The corpus (fuzz/corpus/TARGET, not committed) starts from the seeds fuzz/seeds.tsv lists;
# crashes land in fuzz/artifacts/TARGET. Targets: world_toml satellite_toml arm_toml urdf
# mesh payload (src/fuzz.rs says what each checks). fuzz/dict.txt gives libFuzzer the
# numbers that pass a parser and trouble the checks behind it (1e308, nan, 1e-320, ...).
set -euo pipefail
cd "$(dirname "$0")/.."
target=${1:?usage: fuzz/run.sh TARGET [SECONDS]}
seconds=${2:-600}
corpus=fuzz/corpus/$target
mkdir -p "$corpus"
while IFS=$'\t' read -r t dir suffix; do
  [[ "$t" == "$target" ]] || continue
  while IFS= read -r -d '' f; do
    cp -n "$f" "$corpus/${f//\//_}"
  done < <(find "$dir" -type f -name "*$suffix" -print0)
done < <(grep -v '^#' fuzz/seeds.tsv)
# A unit running longer than this is reported as a hang. payload's world loads tune and
# certify (seconds in a release build, several times that under the fuzzer's
# instrumentation): it gets longer.
timeout=30
[[ "$target" == payload ]] && timeout=120
cd fuzz
exec cargo +nightly fuzz run "$target" "corpus/$target" -- \
  -dict=dict.txt -max_total_time="$seconds" -max_len=65536 -timeout="$timeout" -rss_limit_mb=4096 -print_final_stats=1
