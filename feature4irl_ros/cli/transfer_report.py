"""What ``feature4irl transfer`` writes: ``results.json``, ``table.md`` and ``transfer.png``.

Per task and condition: each method's return (mean ± std over seeds of the 10-test-episode mean), the
normalised score (return − random) / (expert nominal − random) with the random policy measured in
that condition, and whether the expert's own return dropped by ≥ 20 % of |nominal|. Where it did, the
targets of ours: normalised ours ≥ BC's, ≥ GAIL's and ≥ 0.9 × the ceiling's (only those whose methods ran).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from feature4irl_ros.cli.transfer_cells import METHODS
from feature4irl_ros.core.evaluation import normalised_score
from feature4irl_ros.core.transfer import CEILING_FRACTION, EXPERT_DROP, expert_drop

Summary = dict[str, dict[str, dict[str, Any]]]


def condition_names(results: Sequence[Mapping[str, Any]], env_id: str) -> list[str]:
    """Conditions of ``env_id`` in the order the cells list them (nominal first)."""
    names: list[str] = []
    for result in results:
        if result["env_id"] == env_id:
            names += [c["name"] for c in result["cell"]["conditions"] if c["name"] not in names]
    return sorted(names, key=lambda name: name != "nominal")


def summarise(results: Sequence[Mapping[str, Any]]) -> Summary:
    """``{env: {condition: {"methods": {method: {mean, std, n, seeds, normalised, env_steps}}, "random",
    "expert", "expert_drop", "expert_hurt", "targets"}}}`` (``targets``: :func:`targets_of`)."""
    table: Summary = {}
    for env_id in sorted({r["env_id"] for r in results}):
        rows = [r for r in results if r["env_id"] == env_id]

        def means(method: str, condition: str, rows: list[Mapping[str, Any]] = rows) -> list[tuple[int, float]]:
            return [(r["seed"], float(r["conditions"][condition]["return_mean"])) for r in rows
                    if r["method"] == method and condition in r["conditions"]]

        nominal = [v for _, v in means("expert", "nominal")]
        expert_nominal = float(np.mean(nominal)) if nominal else float("nan")
        for condition in condition_names(rows, env_id):
            random = [v for _, v in means("random", condition)]
            floor = float(np.mean(random)) if random else float("nan")
            methods: dict[str, Any] = {}
            for method in METHODS:
                values = means(method, condition)
                if not values:
                    continue
                mean = float(np.mean([v for _, v in values]))
                steps = [r["conditions"][condition].get("env_steps", 0) for r in rows
                         if r["method"] == method and condition in r["conditions"]]
                methods[method] = {"mean": mean, "std": float(np.std([v for _, v in values])), "n": len(values),
                                   "seeds": [s for s, _ in values], "normalised": normalised_score(mean, floor,
                                                                                                   expert_nominal),
                                   "env_steps": float(np.mean(steps))}
            expert = methods.get("expert", {}).get("mean", float("nan"))
            drop = expert_drop(expert_nominal, expert) if np.isfinite(expert) and np.isfinite(expert_nominal) \
                else None
            hurt = drop is not None and drop >= EXPERT_DROP
            table.setdefault(env_id, {})[condition] = {
                "methods": methods, "random": floor, "expert": expert, "expert_drop": drop, "expert_hurt": hurt,
                "targets": targets_of(methods) if hurt else {}}
    return table


# (method, fraction of its normalised score that ours must reach, label)
TARGETS = (("bc", 1.0, "≥ BC"), ("gail", 1.0, "≥ GAIL"),
           ("ceiling", CEILING_FRACTION, f"≥ {CEILING_FRACTION} × ceiling"))


def targets_of(methods: Mapping[str, Mapping[str, Any]]) -> dict[str, bool]:
    """Whether ours' mean normalised score reaches each target whose methods ran: ``{"≥ BC": True, ...}``."""
    ours = methods.get("ours", {}).get("normalised")
    met: dict[str, bool] = {}
    for method, fraction, label in TARGETS:
        other = methods.get(method, {}).get("normalised")
        if ours is not None and other is not None and np.isfinite(ours) and np.isfinite(other):
            met[label] = bool(ours >= fraction * other)
    return met


def _fmt(cell: Mapping[str, Any] | None) -> str:
    if cell is None:
        return "—"
    norm = cell["normalised"]
    score = f" · {norm:.2f}" if norm is not None else ""
    return f"{cell['mean']:.1f} ± {cell['std']:.1f} (n={cell['n']}){score}"


def markdown_table(table: Summary, *, label: str) -> str:
    """One table per task: methods × conditions, and the expert's drop per condition."""
    lines = [f"**{label}**", "",
             "Mean true return over the 10 held-out test episodes, mean ± std over seeds (n = seeds) · normalised "
             "score (return − random) / (expert nominal − random), the random policy measured in that condition.",
             ""]
    for env_id, conditions in table.items():
        names = list(conditions)
        lines += [f"### {env_id}", "", "| method | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
        present = [m for m in METHODS if any(m in conditions[c]["methods"] for c in names)]
        for method in present:
            row = " | ".join(_fmt(conditions[c]["methods"].get(method)) for c in names)
            lines.append(f"| {method} | {row} |")
        drops = []
        for c in names:
            drop = conditions[c]["expert_drop"]
            drops.append("—" if drop is None else f"{100 * drop:+.0f} %" + (" (≥ 20 %)" if conditions[c]["expert_hurt"]
                                                                            else ""))
        lines.append("| expert drop | " + " | ".join(drops) + " |")
        targets = [" · ".join(f"{label} {'met' if ok else 'missed'}" for label, ok in conditions[c]["targets"].items())
                   or "—" for c in names]
        if any(conditions[c]["targets"] for c in names):
            lines.append("| ours' targets | " + " | ".join(targets) + " |")
        lines.append("")
    return "\n".join(lines)


def plot(table: Summary, path: Path) -> None:
    """``transfer.png``: return per method per condition (bars, ± std over seeds), one panel per task."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(table), figsize=(max(5.0, 1.6 * max(len(c) for c in table.values())) * len(table),
                                                      4.0), squeeze=False)
    for ax, (env_id, conditions) in zip(axes[0], table.items(), strict=True):
        names = list(conditions)
        methods = [m for m in METHODS if any(m in conditions[c]["methods"] for c in names)]
        width = 0.8 / max(1, len(methods))
        for i, method in enumerate(methods):
            cells = [conditions[c]["methods"].get(method) for c in names]
            x = np.arange(len(names)) + (i - (len(methods) - 1) / 2) * width
            ax.bar(x, [c["mean"] if c else np.nan for c in cells], width, yerr=[c["std"] if c else 0 for c in cells],
                   label=method, capsize=2)
        ax.set_xticks(np.arange(len(names)), names, rotation=20, fontsize=8)
        ax.set_title(env_id)
        ax.set_ylabel("true return (10 test episodes)")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_results(results: Sequence[Mapping[str, Any]], out: Path, *, label: str, command: str,
                  settings: Mapping[str, Any], complete: bool) -> Summary:
    """Writes ``results.json`` (every cell), ``table.md`` and ``transfer.png``; returns the summary."""
    from feature4irl_ros.cli.experiments import versions

    table = summarise(results)
    record = {"label": label, "command": command, "complete": complete, "versions": versions(),
              "settings": settings, "summary": table, "cells": list(results)}
    (out / "results.json").write_text(json.dumps(record, indent=2) + "\n")
    (out / "table.md").write_text(markdown_table(table, label=label))
    if table:
        plot(table, out / "transfer.png")
    return table
