#!/bin/bash
# A/B of the warm `nsea report paper_sim`: an older tree against this one, in turn.
# usage: benchmarks/ab_report.sh OLD_TREE ROUNDS    (OLD_TREE: e.g. `git worktree add /tmp/old REV`)
# Each tree runs once first (its compile cache warm), then ROUNDS times in turn; prints
# "old SECONDS" / "new SECONDS" lines (take the medians).
set -e
OLD=$1; ROUNDS=${2:-5}; NEW=$(cd "$(dirname "$0")/.." && pwd)
PY="$NEW/.venv/bin/python"
run() { (cd /tmp && PYTHONPATH=$1 "$PY" -m nsea_control.cli report paper_sim --out "/tmp/ab_$2" --no-progress >/dev/null 2>&1); }
run "$OLD" old; run "$NEW" new
for r in $(seq "$ROUNDS"); do
  for t in old new; do
    tree=$OLD; [ $t = new ] && tree=$NEW
    s=$(date +%s.%N); run "$tree" $t; e=$(date +%s.%N)
    echo "$t $(echo "$e - $s" | bc)"
  done
done
