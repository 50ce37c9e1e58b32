#!/bin/bash
# Trains the bundled default model from scratch, with the exact settings models/README.md reports:
#   scripts/train_default_model.sh OUT_DIR [quick]
# 1. the procedural corpus (seed 0); 2. the text encoder, pre-trained once; 3. the target-objective
# model (the default) and the velocity-objective baseline (MFM) at the same budget, sharing that text
# encoder, one thread each, side by side; 4. generation-only copies; 5. the evaluator; 6. the metrics
# table of both against real motion. `quick` shrinks every stage, for a smoke test under 10 minutes.
set -euo pipefail
OUT=${1:?usage: train_default_model.sh OUT_DIR [quick]}
MODE=${2:-full}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
FLOWMOTION=(env PYTHONPATH="$ROOT/python" /usr/bin/python3 -m flowmotion)

if [ "$MODE" = quick ]; then
  CLIPS=1500 TEXT_STEPS=40 STEPS=60 EVALUATOR_STEPS=20 EVAL=(--quick)
else
  CLIPS=12000 TEXT_STEPS=250 STEPS=2000 EVALUATOR_STEPS=130 EVAL=(--quick)  # the full protocol takes hours here
fi
GENERATOR=(--batch-size 32 --learning-rate 2e-4 --ema-decay 0.995 --precision bfloat16 --threads 1 --seed 0
           --checkpoint-every 250)
mkdir -p "$OUT"
started=$(date +%s)
stage() { echo "== $1 ($(( $(date +%s) - started )) s)"; }

stage "corpus: $CLIPS clips"
"${FLOWMOTION[@]}" synth --clips "$CLIPS" --seed 0 --out "$OUT/corpus"
stage "text encoder: $TEXT_STEPS contrastive steps"
"${FLOWMOTION[@]}" train "$OUT/corpus" --out "$OUT/text.pt" --steps 1 --text-steps "$TEXT_STEPS" --batch-size 64 \
  --seed 0 --threads 2 --json
stage "generators: target and velocity objectives, $STEPS steps each, side by side"
for objective in target velocity; do
  "${FLOWMOTION[@]}" train "$OUT/corpus" --out "$OUT/$objective-training.pt" --objective "$objective" \
    --text-encoder-from "$OUT/text.pt" --steps "$STEPS" "${GENERATOR[@]}" --json &
done
wait
for objective in target velocity; do
  "${FLOWMOTION[@]}" export "$OUT/$objective-training.pt" --out "$OUT/$objective.pt"
done
stage "evaluator: $EVALUATOR_STEPS steps"
"${FLOWMOTION[@]}" train-evaluator "$OUT/corpus" --out "$OUT/evaluator.pt" --steps "$EVALUATOR_STEPS" --batch-size 64 \
  --threads 2 --json
stage "evaluation"
"${FLOWMOTION[@]}" eval --evaluator "$OUT/evaluator.pt" --data "$OUT/corpus" "${EVAL[@]}" --out "$OUT/eval" \
  "$OUT/target.pt" "$OUT/velocity.pt"
stage "done: $OUT/target.pt (default model), $OUT/velocity.pt, $OUT/evaluator.pt, $OUT/eval/"
