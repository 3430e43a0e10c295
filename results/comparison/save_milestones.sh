#!/usr/bin/env bash
# Copy each unfinished comparison run's checkpoint, log and config into checkpoints/, so that a
# commit keeps its compute if the machine is lost (checkpoints/README.md says how to go on).
# The kept snapshots are too large to commit (1.6 MB each): their held-out evaluations are
# made now instead (heldout_curve.py, 4 episodes a pattern, only the snapshots not in
# heldout.csv yet) and heldout.csv is kept beside the checkpoint.
#
#   bash results/comparison/save_milestones.sh && git add results/comparison/checkpoints
#
# OUT (default runs) is where run_all.sh writes. A finished run (policy.pt) is skipped and its
# milestone removed: its actor and logs are recorded in runs/ instead.
set -eo pipefail
cd "$(dirname "$0")/../.."
source .venv/bin/activate
source ros2_ws/install/setup.bash      # colcon's setup reads unset variables: -u only after it
set -u
OUT=${OUT:-runs}
DEST=results/comparison/checkpoints
for dir in "$OUT"/cmp_*/; do
    name=$(basename "$dir")
    if [ -f "$dir/policy.pt" ]; then
        rm -f "$DEST/$name.pt" "$DEST/${name}_progress.csv" "$DEST/${name}_config.json" \
            "$DEST/${name}_heldout.csv"
        continue
    fi
    [ -f "$dir/checkpoint.pt" ] || continue
    if compgen -G "$dir/snapshots/*.pt" > /dev/null; then
        python results/heldout_curve.py "$dir" --episodes 4 --out "$dir/heldout.png"
        cp "$dir/heldout.csv" "$DEST/${name}_heldout.csv"
    fi
    # the trainer replaces checkpoint.pt by a rename, so a copy never holds half of one
    cp "$dir/checkpoint.pt" "$DEST/$name.pt"
    cp "$dir/progress.csv" "$DEST/${name}_progress.csv"
    cp "$dir/config.json" "$DEST/${name}_config.json"
    echo "$name: $(tail -n 1 "$dir/progress.csv" | cut -d, -f1-2) saved"
done
