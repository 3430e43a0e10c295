#!/usr/bin/env bash
# The nine runs of the paper's comparisons (issue 15), then one of ours (sdc_gain3), one after another, each
# resumable: a run that has a checkpoint continues from it, a finished one (policy.pt, in OUT or recorded
# in results/comparison/runs/) is skipped.
#
#   bash results/comparison/run_all.sh            # all nine, in the background is wise:
#   nohup bash results/comparison/run_all.sh > runs/comparison.log 2>&1 &
#   bash results/comparison/run_all.sh ere lic    # only these (names as below)
#
# Two instances may run side by side (one on each core, THREADS=1): each run holds a lock,
# OUT/cmp_NAME.lock, and an instance skips a run another one is making.
#
# FRAMES (default 1,536,000 a run, 375 rollouts, against the paper's 1e7), RECIPE (the
# from-scratch recipe every run shares), THREADS (torch threads of the update, default 2;
# 1 when another run shares the two cores), OUT (default runs) and RECORDED (where finished
# runs are kept, default results/comparison/runs) can be set from the environment. Then:
#   python results/paper_comparison.py --group curricula --run eie=runs/cmp_eie ... (README.md)
set -eo pipefail
cd "$(dirname "$0")/../.."
source .venv/bin/activate
source ros2_ws/install/setup.bash      # colcon's setup reads unset variables: -u only after it
set -u
FRAMES=${FRAMES:-1536000}
THREADS=${THREADS:-2}
# The from-scratch recipe that learns past the 0.9 plateau (results/README.md, "A view centred
# on the dot"): the paper's PPO with our keypoint encoder, the window on the dot, input and
# value normalization, a critic that trains the encoder, no entropy bonus, and a KL limit on
# each update (which also makes the late updates about twice as fast).
RECIPE=${RECIPE:---recipe paper --encoder keypoints --laser-crop 24 --value-norm --input-norm --critic-trains-encoder --encoder-lr 5e-5 --actor-lr 3e-4 --c2 0 --target-kl 0.05}
OUT=${OUT:-runs}
RECORDED=${RECORDED:-results/comparison/runs}   # finished runs kept in the repository

ONLY=" $* "
mkdir -p "$OUT"

run() {  # name, then the run's own flags
    local name=$1; shift
    local dir="$OUT/cmp_$name" lock
    if [ "$ONLY" != "  " ] && [[ "$ONLY" != *" $name "* ]]; then return; fi
    if [ -f "$dir/policy.pt" ]; then echo "cmp_$name: done"; return; fi
    # a finished run recorded in results/ is done too, where runs/ is a fresh folder
    if [ -f "$RECORDED/cmp_$name/policy.pt" ]; then echo "cmp_$name: done ($RECORDED)"; return; fi
    exec {lock}>"$dir.lock"
    if ! flock -n "$lock"; then echo "cmp_$name: another instance is making it"; exec {lock}>&-; return; fi
    local resume=()
    [ -f "$dir/checkpoint.pt" ] && resume=(--resume)
    echo "cmp_$name: $(date -u +%FT%TZ) python -m rlp_policy_pkg.train $RECIPE $* --frames $FRAMES --out $dir ${resume[*]}"
    python -m rlp_policy_pkg.train $RECIPE "$@" --frames "$FRAMES" --out "$dir" \
        --workers 1 --threads "$THREADS" --keep-every 102400 --ckpt-every 5 --no-tensorboard --quiet "${resume[@]}"
    exec {lock}>&-
    # a run stopped by a signal saves its checkpoint and exits 0: stop here, not at the next run
    if [ ! -f "$dir/policy.pt" ]; then echo "cmp_$name: stopped before its end"; exit 0; fi
}

# Curricula (Table 8, Fig. 13)
run sdc --curriculum sdc
run ere --curriculum ere
run lic --curriculum lic
run eie --curriculum eie
# Networks under SDC (Fig. 15); lstm is cmp_sdc. fc first, then the rewards, whose dot speeds
# tell whether the combo and miss terms make the actor cautious (results/README.md)
run fc --curriculum sdc --network fc
# Rewards under SDC (Fig. 16); pr_cb_ms is cmp_sdc
run pr_cb --curriculum sdc --reward pr_cb
run pr --curriculum sdc --reward pr
# The networks' other two
run lstm2 --curriculum sdc --network lstm2
run lstm3 --curriculum sdc --network lstm3
# Ours, after the paper's nine: SDC whose r_p factor pays for harder scenes (1 - exp(-3 tau),
# not eq. 24's 1 - exp(-20 tau), under which the paper's SDC lowers its tau)
run sdc_gain3 --curriculum sdc --sdc-gain 3
