#!/bin/bash
# Tables 4 and 5: FRNet trained in the four input settings (F, H, L, S; Hf
# is H's network on F's input) with one schedule for all, each exported,
# quantised and copied to models/frnet/frnet_<setting>.sfnn with its check
# fixture, training curve and log.
#   train/recognition_study.sh DATA VAL OUT EPOCHS [SETTINGS]
# Two runs at a time (one thread each) on a 2-core machine.
set -euo pipefail
data=$1 val=$2 out=$3 epochs=$4 settings=${5:-"F H L S"}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
sparseface=${SPARSEFACE:-$root/build/release/apps/sparseface}
mkdir -p "$out" "$root/models/frnet"
train() { /usr/bin/python3 "$here/train_frnet.py" --data "$data" --val "$val" --out "$out/$1" --setting "$1" \
            --epochs "$epochs" --threads 1 --val-every 400 > "$out/$1.log" 2>&1; }
ship() {
  local s=$1 m=$root/models/frnet
  /usr/bin/python3 "$here/export_frnet.py" --checkpoint "$out/$s/best.pt" -o "$out/frnet_${s}_fp32.sfnn" \
    --calibration-data "$data" --calibration-out "$out/calib_$s.f32" --check-data "$val" \
    --check-out "$m/frnet_$s.check"
  "$sparseface" nn quantize -m "$out/frnet_${s}_fp32.sfnn" -c "$out/calib_$s.f32" -o "$m/frnet_$s.sfnn" --method percentile \
    > "$m/frnet_$s.quantization.txt"
  /usr/bin/python3 "$here/plot_frnet.py" "$out/$s/log.jsonl" -o "$m/frnet_${s}_training.png"
  cp "$out/$s/log.jsonl" "$m/frnet_${s}_training_log.jsonl"
}
set -- $settings
while [ $# -gt 0 ]; do
  if [ $# -ge 2 ]; then train "$1" & train "$2" & wait; ship "$1"; ship "$2"; shift 2
  else train "$1"; ship "$1"; shift; fi
done
