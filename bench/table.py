#!/usr/bin/env python3
"""Renders bench/results/compare.json (written by bench/compare) as the README's Markdown table.

    bench/.venv/bin/python bench/table.py [bench/results/compare.json]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def fmt_us(value: float) -> str:
    if value < 1:
        return f"{value:.3f}"
    if value < 10:
        return f"{value:.2f}"
    return f"{value:.1f}"


def render(report: dict) -> str:
    lines = [
        "| solver (its own timer) | workload | vehicle | median us | p99 us | worst error N "
        "| reported success but off > 1e-6 N | off > 0.1 N |",
        "|---|---|---|---:|---:|---:|---:|---:|",
    ]
    for row in report["rows"]:
        lines.append(
            f"| {row['solver']} | {row['workload']} | {row['vehicle']} "
            f"| {fmt_us(row['median_us'])} | {fmt_us(row['p99_us'])} "
            f"| {row['worst_error_n']:.1e} "
            f"| {row['reported_success_but_off_by_more_than_1e-6_n']} of {row['problems']} "
            f"| {row['off_by_more_than_n']['0.1']} |"
        )
    return "\n".join(lines) + "\n"


def render_targets(report: dict) -> str:
    lines = []
    for check in report.get("targets", []):
        verdict = "holds" if check["holds"] else "FAILS"
        lines.append(f"- {check['vehicle']}: {check['target']}: {check['value']} ({verdict})")
    return "\n".join(lines) + "\n"


def main() -> int:
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else (
        Path(__file__).resolve().parent / "results" / "compare.json"
    )
    report = json.loads(path.read_text())
    sys.stdout.write(render(report))
    sys.stdout.write("\n")
    sys.stdout.write(render_targets(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
