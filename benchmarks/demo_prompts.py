"""Benchmark: the demo's three prompts, several draws each, checked against the labels they name.

Run: PYTHONPATH=python /usr/bin/python3 benchmarks/demo_prompts.py [--model models/flowmotion-default.pt]
         [--draws 8] [--steps 50]
Each prompt is generated at the demo's length (seeds 0, 1, ...; the sampler's defaults otherwise) and
checked by the corpus's label checks (metrics.label_accuracy) against the actions its words name; a
prompt of two actions is checked on two equal windows, as composition generates it. Prints, per
prompt and checked attribute, how many draws passed and what was measured.
"""

from __future__ import annotations

import argparse

import flowmotion
from flowmotion.evaluation import metrics


def _action(family: str, end: float, start: float = 0.0, **fields) -> dict:
    action = {"family": family, "side": "none", "direction": "none", "speed": "none", "count": 0,
              "turn_degrees": 0.0, "start_seconds": start, "end_seconds": end}
    action.update(fields)
    return action


# (prompt, seconds, the actions it names); a clockwise circle turns by -360 degrees.
DEMO = [
    ("a person walks forward and waves with the right hand", 6.0,
     [_action("walk_forward", 3.0, direction="forward"), _action("wave", 6.0, 3.0, side="right")]),
    ("a person jumps forward twice", 3.0, [_action("jump_forward", 3.0, direction="forward", count=2)]),
    ("a person walks in a clockwise circle", 7.0,
     [_action("walk_circle", 7.0, direction="clockwise", turn_degrees=-360.0)]),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="models/flowmotion-default.pt")
    parser.add_argument("--draws", type=int, default=8)
    parser.add_argument("--steps", type=int, default=50, help="Euler steps (the demo's Standard quality: 50)")
    args = parser.parse_args()
    generator = flowmotion.Generator.load(args.model)
    for prompt, seconds, actions in DEMO:
        motions = generator.generate(prompt, seconds=seconds, n=args.draws, seed=0, steps=args.steps)
        labels = {"id": "demo", "frames": round(seconds * generator.fps), "fps": generator.fps,
                  "actions": [dict(a, order=i) for i, a in enumerate(actions)]}
        checks = metrics.label_accuracy([m.joints for m in motions], [labels] * len(motions))["checks"]
        print(f"{prompt!r} ({seconds:g} s, clauses: {' | '.join(motions[0].clauses)})")
        attributes = {}
        for check in checks:
            attributes.setdefault((check["action"], check["attribute"]), []).append(check)
        for (action, attribute), found in attributes.items():
            passed = sum(c["passed"] for c in found)
            print(f"  {actions[action]['family']} {attribute} (expected {found[0]['expected']}): "
                  f"{passed}/{len(found)}; measured {', '.join(c['measured'] for c in found)}")


if __name__ == "__main__":
    main()
