#!/usr/bin/env bash
# Regenerate what the leaderboard shows from the installed sources, as committed:
#   1. retrain the shipped agents (wbc-bench train, the configs' budgets, training seeds
#      $SEEDS, default 0 1 2; $JOBS runs at a time, default 2) and copy them into
#      baselines/checkpoints/ (only when --retrain is given: see baselines/README.md for the
#      wall time);
#   2. evaluate the quick and standard protocols for the reference policies (MCB, its variants,
#      HMCB, the per-category `reference`, pd_hold, zero) and the agents (--workers 2; standard: ~3 min
#      per reference controller);
#   3. evaluate the quick protocol for MCB, its variants, HMCB and pd_hold on each zoo robot
#      ($ZOO, default talos g1 alexander; --env robot=NAME: a table per robot; needs the
#      [robots] extra);
#   4. write leaderboard/LEADERBOARD.md and index.html.
# Usage: bash scripts/regenerate_leaderboard.sh [--retrain [--resume]] [--train-only] [--quick-only]
# (--train-only: step 1 alone; --resume: a run of out/train/ with a checkpoint continues from it,
# wbc-bench train --resume, instead of starting anew: long budgets over several sittings)
set -euo pipefail
cd "$(dirname "$0")/.."
WB=.venv/bin/wbc-bench
AGENTS="ppo:wbc_bench/Push-v0 sac:wbc_bench/Push-v0 residual_ppo:wbc_bench/Push-v0 ppo:wbc_bench/BalanceMixture-v0"
SEEDS=${SEEDS:-"0 1 2"}
ZOO=${ZOO:-"talos g1 alexander"}
JOBS=${JOBS:-2}
train_one() {  # ALGO ENV SEED: train one run (or, with --resume, continue it) and ship it
  local algo=$1 env=$2 seed=$3 name="${1}_${2#wbc_bench/}_s$3" res=""
  if [[ -n "$RESUME" && -f "out/train/$name/checkpoints/resume.json" ]]; then
    res="--resume"
  else
    rm -rf "out/train/$name" "out/train/$name.log"  # a fresh run: its log starts anew too
  fi
  mkdir -p out/train
  OMP_NUM_THREADS=1 $WB train --algo "$algo" --env "$env" --seed "$seed" --out "out/train/$name" --no-progress \
      --no-tensorboard $res >> "out/train/$name.log" 2>&1 || { echo "training $name failed: out/train/$name.log" >&2; return 1; }
  mkdir -p "baselines/checkpoints/$name"
  for f in model.zip vecnormalize.pkl metadata.json evaluations.json; do cp "out/train/$name/$f" "baselines/checkpoints/$name/$f"; done
  echo "trained $name"
}
RESUME=""
[[ " $* " == *" --resume "* ]] && RESUME=1
export -f train_one
export WB RESUME
if [[ " $* " == *" --retrain "* ]]; then
  for seed in $SEEDS; do for spec in $AGENTS; do echo "${spec%%:*} ${spec#*:} $seed"; done; done |
    xargs -P "$JOBS" -L 1 bash -c 'train_one "$@"' _
fi
[[ " $* " == *" --train-only "* ]] && exit 0
protocols="quick standard"
[[ " $* " == *" --quick-only "* ]] && protocols="quick"
R=leaderboard/results
for proto in $protocols; do
  pols="mcb mcb_plus mcb_pc mcb_act hmcb reference pd_hold zero"
  for p in $pols; do
    rm -f "$R/${p}_$proto.json"
    $WB evaluate --policy "$p" --protocol "$proto" --workers 2 --out "$R/${p}_$proto.json" --quiet
  done
  for seed in $SEEDS; do
    a="residual_ppo_Push-v0_s$seed"
    rm -f "$R/sb3_${a}_$proto.json"
    $WB evaluate --policy "sb3:baselines/checkpoints/$a" --protocol "$proto" --workers 2 \
        --out "$R/sb3_${a}_$proto.json" --quiet
    for a in ppo_Push-v0_s$seed sac_Push-v0_s$seed ppo_BalanceMixture-v0_s$seed; do
      [[ -d "baselines/checkpoints/$a" ]] || continue  # an agent shipped for some seeds only
      rm -f "$R/sb3_${a}_$proto.json"
      $WB evaluate --policy "sb3:baselines/checkpoints/$a" --protocol "$proto" --workers 2 --env control=pd \
          --out "$R/sb3_${a}_$proto.json" --quiet
    done
  done
done
for robot in $ZOO; do
  for p in mcb mcb_plus mcb_pc mcb_act hmcb pd_hold; do
    rm -f "$R/${p}_quick_$robot.json"
    $WB evaluate --policy "$p" --protocol quick --workers 2 --env "robot=$robot" --out "$R/${p}_quick_$robot.json" --quiet
  done
done
$WB leaderboard
.venv/bin/python scripts/learning_curves.py
