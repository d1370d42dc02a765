#!/usr/bin/env bash
# The paper's loss ablation at CPU scale (docs/training.md): XYZNet trained on synthetic data
# with the A(M)GPD loss, the ADD-S loss and the certified loss ($LOSSES), same data, budget and
# seed, each evaluated on held-out synthetic images. Two datasets: T-LESS obj 5 (2-fold) + obj 27
# (4-fold), and the YCB-V bowl (continuous axis). Writes OUT/{data,runs,eval}/ and OUT/table.md.
#
#   scripts/ablation.sh [OUT]    (default target/ablation; STEPS=… WIDTH=… RES=… BATCH=… to resize,
#                                 GPSYM=path/to/gpsym to use an existing build)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-target/ablation}"
SHARED="${GPSYM_SHARED:-../shared}"
STEPS="${STEPS:-1200}"
WIDTH="${WIDTH:-0.25}"
RES="${RES:-64}"
BATCH="${BATCH:-8}"
# Model points of the ADD-S loss (the A(M)GPD loss uses none): its nearest-point search costs
# pixels × points² per crop, 128 keeps the ADD-S run's step time near the A(M)GPD run's.
MODEL_POINTS="${MODEL_POINTS:-128}"
SEED="${SEED:-7}"
# The training losses compared: the paper's A(M)GPD, the ADD-S baseline, and the certified loss
# (A(M)GPD where its certificate holds, else GSD; docs/training.md).
LOSSES="${LOSSES:-amgpd adds certified}"
TRAIN_IMAGES="${TRAIN_IMAGES:-150}"
TEST_IMAGES="${TEST_IMAGES:-40}"
# The gpsym binary to use (default: a release build with the trainer).
if [ -z "${GPSYM:-}" ]; then
  cargo build --release --features train
  GPSYM=target/release/gpsym
fi
gpsym() { "$GPSYM" "$@"; }

mkdir -p "$OUT/data" "$OUT/runs" "$OUT/eval"
# name | models | objects
sets=("tless|$SHARED/data/tless/models|5,27" "ycbv|$SHARED/data/ycbv/models|13")
for entry in "${sets[@]}"; do
  IFS='|' read -r name models objects <<<"$entry"
  [ -d "$OUT/data/$name-train" ] || gpsym synth --models "$models" --objects "$objects" \
    --images "$TRAIN_IMAGES" --seed 1 --out "$OUT/data/$name-train" --quiet
  [ -d "$OUT/data/$name-test" ] || gpsym synth --models "$models" --objects "$objects" \
    --images "$TEST_IMAGES" --seed 2 --out "$OUT/data/$name-test" --quiet
  train_one() {
    local loss="$1" run="$OUT/runs/$name-$1"
    if [ ! -f "$run/done" ]; then
      rm -rf "$run"
      gpsym train --data "$OUT/data/$name-train" --models "$models" --objects "$objects" \
        --loss "$loss" --steps "$STEPS" --batch-size "$BATCH" --width-mult "$WIDTH" \
        --resolution "$RES" --seed "$SEED" --model-points "$MODEL_POINTS" --log-every 50 --checkpoint-every 500 --out "$run" \
        > "$OUT/runs/$name-$loss.log" 2>&1
      touch "$run/done"
    fi
  }
  # The trainings are independent (one CPU core each at this size): two at a time.
  pids=()
  for loss in $LOSSES; do
    train_one "$loss" & pids+=($!)
    if [ "${#pids[@]}" -ge 2 ]; then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
  done
  for p in "${pids[@]}"; do wait "$p"; done
  for loss in $LOSSES; do
    gpsym eval --run "$OUT/runs/$name-$loss" --data "$OUT/data/$name-test" --json "$OUT/eval/$name-$loss.json"
  done
done

python3 - "$OUT" <<'PY'
import json, sys, pathlib
out = pathlib.Path(sys.argv[1])
f2 = lambda v: "–" if v is None else f"{v:.2f}"  # runs saved before the GSD have no GSD AUC
rows = ["| data | training loss | object | crops | ADD-S AUC | ADD(S) AUC | A(M)GPD AUC | GSD AUC |",
        "|---|---|---|---|---|---|---|---|"]
for f in sorted((out / "eval").glob("*.json")):
    name, loss = f.stem.split("-")
    r = json.loads(f.read_text())
    rows.append(f"| {name} | {loss} | all | {r['samples']} | {r['adds_auc']:.2f} | "
                f"{r['add_or_adds_auc']:.2f} | {r['amgpd_auc']:.2f} | {f2(r.get('gsd_auc'))} |")
    for o in r.get("per_object", []):
        rows.append(f"| {name} | {loss} | {o['obj_id']} | {o['samples']} | {o['adds_auc']:.2f} | "
                    f"{o['add_or_adds_auc']:.2f} | {o['amgpd_auc']:.2f} | {f2(o.get('gsd_auc'))} |")
(out / "table.md").write_text("\n".join(rows) + "\n")
print("\n".join(rows))
PY
