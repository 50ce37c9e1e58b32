"""Reports of an evaluation (protocol.evaluate): the FlowMotion paper's Table 1 layout as Markdown
and JSON, the steps and guidance sweeps (its Table 3 and Fig. 8) as tables and PNG plots, and its
Fig. 1-style scatter of FID against |Jitter - Jitter_real|. Plots use matplotlib's Agg backend."""

from __future__ import annotations

import os
from typing import List, Mapping, Optional

from .protocol import save_json

# Table 1's columns, then ours: (metric key, header, digits, scale). Arrows: lower / closer to real
# / higher is better.
COLUMNS = (
    ("fid", "FID ↓", 3, 1.0),
    ("diversity", "Diversity →", 3, 1.0),
    ("jitter", "Jitter →", 2, 1.0),
    ("fid_j", "FID-J ↓", 3, 1.0),
    ("mm_dist", "MM-Dist ↓", 3, 1.0),
    ("multimodality", "MModality ↑", 3, 1.0),
    ("r_precision_top1", "R-prec. top 1 ↑", 3, 1.0),
    ("r_precision_top2", "top 2 ↑", 3, 1.0),
    ("r_precision_top3", "top 3 ↑", 3, 1.0),
    ("seconds_per_sample", "s / sample ↓", 3, 1.0),
    ("foot_skating", "Foot skating ↓", 3, 1.0),
    ("penetration", "Penetration (cm) ↓", 2, 100.0),
    ("label_accuracy", "Label acc. ↑", 3, 1.0),
    ("label_accuracy_single", "1 action ↑", 3, 1.0),
    ("label_accuracy_sequence", "2-3 actions ↑", 3, 1.0),
)


def _cell(row: dict, key: str, digits: int, scale: float) -> str:
    if key in ("fid_j", "multimodality"):
        value = row.get(key)
        return "–" if value is None else f"{value * scale:.{digits}f}"
    summary = row["metrics"].get(key)
    if summary is None:
        return "–"
    return f"{summary['mean'] * scale:.{digits}f} ± {summary['interval'] * scale:.{digits}f}"


def _parameters(row: dict) -> str:
    count = row.get("parameters")
    return "–" if count is None else f"{count / 1e6:.2f} M"


def _sampling(protocol: dict, rows: List[dict]) -> str:
    # Results written before composition and smoothing existed generated every prompt whole, unsmoothed;
    # those written before length estimators existed composed on equal parts (no row says otherwise).
    composition = ("Prompts of several actions generated clause by clause (composition on)"
                   if protocol.get("compose", False) else "Every prompt generated whole (composition off)")
    if protocol.get("compose", False):
        sized = [row["label"] for row in rows if row.get("length_estimator")]
        equal = [row["label"] for row in rows if row.get("length_estimator") is False]
        if sized:
            composition += ", clauses sized by the checkpoint's length estimator for " + ", ".join(sized)
        if equal:
            composition += (", and" if sized else ",") + " on equal parts for " + ", ".join(equal)
    sigma = protocol.get("smoothing", 0.0)
    smoothing = f"output smoothed over time (sigma {sigma:g} frames)" if sigma > 0 else "output not smoothed"
    # Results written before the time grid had an exponent used the uniform one.
    exponent = protocol.get("time_exponent", 1.0)
    grid = ("flow solvers on the uniform time grid" if exponent == 1 else
            f"flow solvers' time grid (i / steps)^{exponent:g}")
    # Results written before the protocol had a precision computed in float32.
    precision = "network in bfloat16" if protocol.get("precision", "float32") == "bfloat16" else "network in float32"
    return f"{composition}; {smoothing}; {grid}; {precision}."


def _heading(result: dict, title: str) -> List[str]:
    protocol = result["protocol"]
    lines = [f"# {'QUICK ' if result['quick'] else ''}{title}", ""]
    if result["quick"]:
        lines += ["**QUICK run: fewer replications, texts, MultiModality generations and solver steps than the "
                  "protocol; not comparable with published figures.**", ""]
    lines += [f"Data: `{result['data']}` (split `{result['split']}`, {result['split_items']} items), evaluator "
              f"`{result['evaluator']}`. {protocol['replications']} replications of {result['texts_per_replication']} "
              f"texts (mean ± 95% interval); MultiModality over {protocol['mm_prompts']} prompts x "
              f"{protocol['mm_generations']} generations. {_sampling(protocol, result['rows'])} Wall time "
              f"{result['seconds']:.0f} s.", ""]
    return lines


def markdown_table(result: dict, title: str = "Evaluation") -> str:
    """The result in Table 1's layout, our extra columns at the right."""
    headers = ["Method", "Solver", "Steps", "Guidance", "#params"] + [header for _, header, _, _ in COLUMNS]
    lines = _heading(result, title)
    lines += ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for row in result["rows"]:
        cells = [row["label"], row["solver"] or "–", "–" if row["steps"] is None else str(row["steps"]),
                 "–" if row["guidance"] is None else f"{row['guidance']:g}", _parameters(row)]
        cells += [_cell(row, key, digits, scale) for key, _, digits, scale in COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    if result.get("fid_j_rule"):
        lines += ["", f"FID-J outliers by the {result['fid_j_rule']} rule."]
    if result["notes"]:
        lines += ["", "Notes:"] + [f"- {note}" for note in result["notes"]]
    return "\n".join(lines) + "\n"


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _quick_title(result: dict, title: str) -> str:
    return f"QUICK: {title}" if result["quick"] else title


def plot_fid_jitter(result: dict, path: str | os.PathLike) -> None:
    """Fig. 1-style: FID against |Jitter - Jitter_real|, the real motion at the origin."""
    plt = _pyplot()
    real_jitter = result["rows"][0]["metrics"]["jitter"]["mean"]
    figure, axes = plt.subplots(figsize=(6, 4.5))
    for row in result["rows"]:
        x = abs(row["metrics"]["jitter"]["mean"] - real_jitter)
        y = row["metrics"]["fid"]["mean"]
        real = row["checkpoint"] is None
        axes.scatter([x], [y], marker="*" if real else "o", s=120 if real else 50)
        axes.annotate(row["label"], (x, y), textcoords="offset points", xytext=(5, 5), fontsize=8)
    axes.set_xlabel("|Jitter − Jitter_real| (m/s³)")
    axes.set_ylabel("FID")
    axes.set_xlim(left=0)
    axes.set_ylim(bottom=0)
    axes.set_title(_quick_title(result, "Fidelity against smoothness"))
    axes.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(os.fspath(path), dpi=120)
    plt.close(figure)


def plot_sweep(result: dict, parameter: str, path: str | os.PathLike) -> None:
    """FID, Jitter, R-precision top 3 and seconds per sample of the generator rows against
    `parameter` ("steps" or "guidance"), the real motion's values as dashed lines."""
    plt = _pyplot()
    rows = [row for row in result["rows"] if row["checkpoint"] is not None]
    real = result["rows"][0]["metrics"]
    x = [row[parameter] for row in rows]
    panels = (("fid", "FID"), ("jitter", "Jitter (m/s³)"), ("r_precision_top3", "R-precision top 3"),
              ("seconds_per_sample", "seconds / sample"))
    figure, grid = plt.subplots(2, 2, figsize=(9, 6.5))
    for axes, (key, label) in zip(grid.flat, panels):
        means = [row["metrics"][key]["mean"] for row in rows]
        half = [row["metrics"][key]["interval"] for row in rows]
        axes.errorbar(x, means, yerr=half, marker="o", capsize=3)
        if real.get(key) is not None:
            axes.axhline(real[key]["mean"], linestyle="--", color="grey", label="real motion")
            axes.legend(fontsize=8)
        if parameter == "steps":
            axes.set_xscale("log")
        axes.set_xlabel("solver steps" if parameter == "steps" else "guidance scale")
        axes.set_ylabel(label)
        axes.grid(alpha=0.3)
    figure.suptitle(_quick_title(result, f"{parameter} sweep of {rows[0]['checkpoint']}"))
    figure.tight_layout()
    figure.savefig(os.fspath(path), dpi=120)
    plt.close(figure)


def write_report(result: dict, out_dir: str | os.PathLike, stem: str, title: str,
                 sweep: Optional[str] = None) -> List[str]:
    """Writes STEM.md, STEM.json and, for the generator rows, STEM_fid_jitter.png (and with `sweep`
    a parameter, STEM.png of the sweep) into out_dir; returns the paths written."""
    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    written = [os.path.join(out_dir, f"{stem}.md"), os.path.join(out_dir, f"{stem}.json")]
    with open(written[0], "w", encoding="utf-8") as file:
        file.write(markdown_table(result, title))
    save_json(result, written[1])
    if len(result["rows"]) > 1:
        written.append(os.path.join(out_dir, f"{stem}_fid_jitter.png"))
        plot_fid_jitter(result, written[-1])
        if sweep:
            written.append(os.path.join(out_dir, f"{stem}.png"))
            plot_sweep(result, sweep, written[-1])
    return written


def sweep_subset(result: dict, labels: Mapping[str, str]) -> dict:
    """The real row, then one row per entry of `labels` (the label to show -> the label of the evaluated
    row to show under it: a setting two sweeps share is evaluated once), FID-J as computed over all."""
    evaluated = {row["label"]: row for row in result["rows"]}
    rows = [{**evaluated[source], "label": shown} for shown, source in labels.items()]
    return {**result, "rows": [result["rows"][0], *rows]}
