#!/bin/bash
# Trains the bundled default model from scratch, with the exact settings models/README.md reports:
#   scripts/train_default_model.sh OUT_DIR [quick]
# 1. the procedural corpus (seed 0); 2. the text encoder, pre-trained once; 3. the three methods at the
# same small budget, sharing that text encoder, one thread each, side by side: the target objective
# (FlowMotion), the velocity objective (MFM) and the diffusion baseline (MDM-style); 4. the default
# model and its velocity baseline at the full budget, side by side: new runs with word tokens (the
# network also attends to the text encoder's per-word features) from their first step, STEPS steps,
# the learning rate constant until its last DECAY_STEPS steps, which lower it linearly to 0;
# 5. generation-only copies, each given a length estimator (fit-lengths: durations read from the words,
# which size the clauses of a composed prompt), and the default model's guidance distilled into one
# network pass a step (ONE_PASS_STEPS steps, the last half decaying; it keeps the teacher's length
# estimator), then reflowed for sampling in a few steps (REFLOW_STEPS steps, the last REFLOW_DECAY
# decaying), exported likewise; 6. the evaluator; 7. the metrics of the three methods at
# the small budget, and of the default model against the velocity baseline at the full one, every
# prompt generated whole, unsmoothed, on the uniform time grid (where the networks alone are compared);
# 8. the sweeps of the default model, likewise; 9. the default model and the velocity baseline at the
# sampler's defaults (prompts of several actions composed clause by clause, the solver's time grid
# (i/N)^2, the output smoothed), with the one-pass model beside them, and the default model composed
# but unsmoothed; 10. the first three again with FID_SAMPLES texts a replication rather than QUICK's
# 32, whose FID floor (real motion against itself, 0.19) hides a difference of 0.01.
# `quick` shrinks every stage, for a smoke test under 10 minutes.
set -euo pipefail
OUT=${1:?usage: train_default_model.sh OUT_DIR [quick]}
MODE=${2:-full}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
FLOWMOTION=(env PYTHONPATH="$ROOT/python" /usr/bin/python3 -m flowmotion)

if [ "$MODE" = quick ]; then
  CLIPS=1500 TEXT_STEPS=40 SMALL_STEPS=30 STEPS=60 DECAY_STEPS=20 ONE_PASS_STEPS=20 REFLOW_STEPS=10 REFLOW_DECAY=5
  FINAL_REPLICATIONS=3 FID_SAMPLES=64 FID_REPLICATIONS=2 EVALUATOR_STEPS=20 STEPS_LIST=1,10 GUIDANCE_LIST=1,2.5
else
  CLIPS=12000 TEXT_STEPS=250 SMALL_STEPS=2000 STEPS=13000 DECAY_STEPS=5250 ONE_PASS_STEPS=2000 REFLOW_STEPS=2400
  REFLOW_DECAY=1000
  FINAL_REPLICATIONS=10 FID_SAMPLES=256 FID_REPLICATIONS=5 EVALUATOR_STEPS=2000 STEPS_LIST=1,2,5,10,20,50,100
  GUIDANCE_LIST=0.5,1,1.5,2,2.5,3,3.5,4,4.5,5
fi
EVAL=(--quick)  # the full protocol takes hours here
# The tables first made before composition, smoothing and the time grid existed: every prompt whole,
# unsmoothed, on the uniform grid.
WHOLE=(--no-compose --smoothing 0 --time-exponent 1)
GENERATOR=(--batch-size 32 --learning-rate 2e-4 --ema-decay 0.995 --precision bfloat16 --threads 1
           --checkpoint-every 250 --json)
mkdir -p "$OUT"
started=$(date +%s)
stage() { echo "== $1 ($(( $(date +%s) - started )) s)"; }

stage "corpus: $CLIPS clips"
"${FLOWMOTION[@]}" synth --clips "$CLIPS" --seed 0 --out "$OUT/corpus"
stage "text encoder: $TEXT_STEPS contrastive steps"
"${FLOWMOTION[@]}" train "$OUT/corpus" --out "$OUT/text.pt" --steps 1 --text-steps "$TEXT_STEPS" --batch-size 64 \
  --seed 0 --threads 2 --json
stage "target, velocity and diffusion objectives: $SMALL_STEPS steps each, side by side"
for objective in target velocity diffusion; do
  "${FLOWMOTION[@]}" train "$OUT/corpus" --out "$OUT/$objective-training.pt" --objective "$objective" \
    --text-encoder-from "$OUT/text.pt" --steps "$SMALL_STEPS" --seed 0 "${GENERATOR[@]}" &
done
wait
for objective in target velocity diffusion; do
  "${FLOWMOTION[@]}" export "$OUT/$objective-training.pt" --out "$OUT/$objective-$SMALL_STEPS.pt"
done
stage "target and velocity objectives with word tokens: $STEPS steps (the last $DECAY_STEPS decaying), side by side"
for objective in target velocity; do
  "${FLOWMOTION[@]}" train "$OUT/corpus" --out "$OUT/$objective-words-training.pt" --objective "$objective" \
    --text-encoder-from "$OUT/text.pt" --word-tokens --steps "$STEPS" --decay-steps "$DECAY_STEPS" --seed 0 \
    "${GENERATOR[@]}" &
done
wait
stage "generation-only copies with length estimators (fitted to the corpus's captions of one action)"
for objective in target velocity; do
  "${FLOWMOTION[@]}" export "$OUT/$objective-words-training.pt" --out "$OUT/$objective-words-$STEPS.pt"
  "${FLOWMOTION[@]}" fit-lengths "$OUT/$objective-words-$STEPS.pt" --data "$OUT/corpus"
done
cp "$OUT/target-words-$STEPS.pt" "$OUT/target.pt"
stage "guidance in one pass: distilled from the default model, $ONE_PASS_STEPS steps"
"${FLOWMOTION[@]}" train "$OUT/corpus" --out "$OUT/one-pass-training.pt" --guidance-teacher "$OUT/target.pt" \
  --steps "$ONE_PASS_STEPS" --decay-steps $((ONE_PASS_STEPS / 2)) --seed 0 "${GENERATOR[@]}" --learning-rate 1e-4 --threads 2
"${FLOWMOTION[@]}" export "$OUT/one-pass-training.pt" --out "$OUT/one-pass-teacher.pt"  # with the teacher's length estimator
stage "few steps: the one-pass model reflowed, $REFLOW_STEPS steps"
"${FLOWMOTION[@]}" train "$OUT/corpus" --out "$OUT/reflow-training.pt" --reflow-teacher "$OUT/one-pass-teacher.pt" \
  --steps "$REFLOW_STEPS" --decay-steps "$REFLOW_DECAY" --seed 0 "${GENERATOR[@]}" --learning-rate 1e-4 --threads 2
"${FLOWMOTION[@]}" export "$OUT/reflow-training.pt" --out "$OUT/one-pass.pt"
stage "evaluator: $EVALUATOR_STEPS steps"
"${FLOWMOTION[@]}" train-evaluator "$OUT/corpus" --out "$OUT/evaluator.pt" --steps "$EVALUATOR_STEPS" --batch-size 64 \
  --threads 2 --json
stage "evaluation: the three methods at $SMALL_STEPS steps"
"${FLOWMOTION[@]}" eval --evaluator "$OUT/evaluator.pt" --data "$OUT/corpus" "${EVAL[@]}" "${WHOLE[@]}" --out "$OUT/eval-$SMALL_STEPS" \
  "$OUT/target-$SMALL_STEPS.pt" "$OUT/velocity-$SMALL_STEPS.pt" "$OUT/diffusion-$SMALL_STEPS.pt"
stage "evaluation: the default model and the velocity baseline"
"${FLOWMOTION[@]}" eval --evaluator "$OUT/evaluator.pt" --data "$OUT/corpus" "${EVAL[@]}" "${WHOLE[@]}" \
  --replications "$FINAL_REPLICATIONS" --out "$OUT/eval-final" \
  "$OUT/target-words-$STEPS.pt" "$OUT/velocity-words-$STEPS.pt"
stage "sweeps of the default model: solver steps and guidance"
"${FLOWMOTION[@]}" sweep --evaluator "$OUT/evaluator.pt" --data "$OUT/corpus" "${EVAL[@]}" "${WHOLE[@]}" --out "$OUT/sweep" \
  --steps-list "$STEPS_LIST" --guidance-list "$GUIDANCE_LIST" "$OUT/target.pt"
stage "evaluation: the default model and the velocity baseline at the sampler's defaults (composition, smoothing)"
"${FLOWMOTION[@]}" eval --evaluator "$OUT/evaluator.pt" --data "$OUT/corpus" "${EVAL[@]}" \
  --replications "$FINAL_REPLICATIONS" --out "$OUT/eval-sampling" \
  "$OUT/target-words-$STEPS.pt" "$OUT/velocity-words-$STEPS.pt" "$OUT/one-pass.pt"
"${FLOWMOTION[@]}" eval --evaluator "$OUT/evaluator.pt" --data "$OUT/corpus" "${EVAL[@]}" --smoothing 0 \
  --replications "$FINAL_REPLICATIONS" --out "$OUT/eval-sampling-unsmoothed" "$OUT/target-words-$STEPS.pt"
stage "evaluation: the same two with $FID_SAMPLES texts a replication, for FID"
"${FLOWMOTION[@]}" eval --evaluator "$OUT/evaluator.pt" --data "$OUT/corpus" "${EVAL[@]}" --samples "$FID_SAMPLES" \
  --replications "$FID_REPLICATIONS" --out "$OUT/eval-sampling-fid" \
  "$OUT/target-words-$STEPS.pt" "$OUT/velocity-words-$STEPS.pt" "$OUT/one-pass.pt"
stage "done: $OUT/target.pt (default model), $OUT/one-pass.pt (its guidance in one pass), $OUT/evaluator.pt, $OUT/eval-$SMALL_STEPS/, $OUT/eval-final/, $OUT/sweep/, $OUT/eval-sampling/, $OUT/eval-sampling-unsmoothed/, $OUT/eval-sampling-fid/"
