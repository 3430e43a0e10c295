#!/usr/bin/env bash
# Copy each unfinished comparison run's checkpoint, log and config into checkpoints/, so that a
# commit keeps its compute if the machine is lost (checkpoints/README.md says how to go on).
#
#   bash results/comparison/save_milestones.sh && git add results/comparison/checkpoints
#
# OUT (default runs) is where run_all.sh writes. A finished run (policy.pt) is skipped and its
# milestone removed: its actor and logs are recorded in runs/ instead.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-runs}
DEST=results/comparison/checkpoints
for dir in "$OUT"/cmp_*/; do
    name=$(basename "$dir")
    if [ -f "$dir/policy.pt" ]; then
        rm -f "$DEST/$name.pt" "$DEST/${name}_progress.csv" "$DEST/${name}_config.json"
        continue
    fi
    [ -f "$dir/checkpoint.pt" ] || continue
    # the trainer replaces checkpoint.pt by a rename, so a copy never holds half of one
    cp "$dir/checkpoint.pt" "$DEST/$name.pt"
    cp "$dir/progress.csv" "$DEST/${name}_progress.csv"
    cp "$dir/config.json" "$DEST/${name}_config.json"
    echo "$name: $(tail -n 1 "$dir/progress.csv" | cut -d, -f1-2) saved"
done
