#!/bin/bash
# Table 3 (the loss ablation): the same network, data and number of steps
# for each of the four losses, then one-pass errors on the test pairs.
#   train/ablation.sh DATA VAL OUT STEPS [PAIRS]
# Two runs at a time (one thread each) on a 2-core machine.
set -euo pipefail
data=$1 val=$2 out=$3 steps=$4 pairs=${5:-500}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
run() { /usr/bin/python3 "$here/train_drnet.py" --data "$data" --val "$val" --out "$out/$1" --loss "$1" \
          --steps "$steps" --threads 1 --val-every 250 > "$out/$1.log" 2>&1; }
run paper & run quaternion-l1 & wait
run axis-angle-l1 & run axis-angle-l2 & wait
for set in standard difficult; do
  /usr/bin/python3 "$here/eval_drnet.py" --set $set --pairs "$pairs" --json \
    quaternion-l2=$out/paper/best.pt quaternion-l1=$out/quaternion-l1/best.pt \
    axis-angle-l1=$out/axis-angle-l1/best.pt axis-angle-l2=$out/axis-angle-l2/best.pt > "$out/table3_$set.json"
done
