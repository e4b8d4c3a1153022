#!/usr/bin/env bash
# The suite several times in a row beside two CPU hogs (`yes > /dev/null`), to find tests that
# fail only on a busy machine. Run it from a checkout whose environment runs the suite:
#
#     bash scripts/flake_hunt.sh [RUNS]      # default 5; prints one line a run, exits 1 if any failed
set -u
cd "$(dirname "$0")/.."
runs=${1:-5}
yes > /dev/null & h1=$!
yes > /dev/null & h2=$!
trap 'kill $h1 $h2 2>/dev/null' EXIT
failed=0
for i in $(seq 1 "$runs"); do
  start=$(date +%s)
  log=$(mktemp)
  pytest -q -p no:cacheprovider > "$log" 2>&1 || failed=1
  echo "run $i: $(( $(date +%s) - start )) s: $(tail -n 1 "$log")"
  grep '^FAILED' "$log"
  rm -f "$log"
done
exit $failed
