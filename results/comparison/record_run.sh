#!/usr/bin/env bash
# Record finished comparison runs in runs/ here: each one's actor, training log, config and
# held-out curve (its kept snapshots at tau = 1, 4 episodes a pattern), and drop its milestone.
#
#   bash results/comparison/record_run.sh pr lstm2     # runs/cmp_pr -> results/comparison/runs/cmp_pr
#
# Then the group's tables: paper_comparison.py, as README.md shows. OUT (default runs) is where
# run_all.sh wrote the run.
set -eo pipefail
cd "$(dirname "$0")/../.."
source .venv/bin/activate
source ros2_ws/install/setup.bash      # colcon's setup reads unset variables: -u only after it
set -u
OUT=${OUT:-runs}
[ $# -gt 0 ] || { echo "usage: record_run.sh NAME [NAME ...] (as in run_all.sh: pr, lstm2, ...)" >&2; exit 2; }
for name in "$@"; do
    src=$OUT/cmp_$name
    dest=results/comparison/runs/cmp_$name
    if [ ! -f "$src/policy.pt" ]; then echo "record_run: $src has no policy.pt: not finished" >&2; exit 1; fi
    # snapshots already in heldout.csv are not evaluated again
    python results/heldout_curve.py "$src" --episodes 4 --out "$src/heldout.png"
    mkdir -p "$dest"
    cp "$src/policy.pt" "$src/progress.csv" "$src/config.json" "$src/heldout.csv" "$dest/"
    rm -f "results/comparison/checkpoints/cmp_$name.pt" "results/comparison/checkpoints/cmp_${name}_progress.csv" \
        "results/comparison/checkpoints/cmp_${name}_config.json" "results/comparison/checkpoints/cmp_${name}_heldout.csv"
    echo "cmp_$name: recorded in $dest"
done
