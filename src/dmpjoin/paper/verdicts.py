"""The claims in ``report.md``: the table at a glance, each claim's criteria with their
verdicts, and why a failed criterion failed, written from the numbers of ``results.json``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

#: The experiments of the claim table, in its column order.
STUDIES = ("couplets/paper", "couplets/improved", "lasa/paper", "lasa/improved")


def _verdict(passed: bool) -> str:
    return "**PASS**" if passed else "**FAIL**"


def _claims_for(results: Mapping[str, Any], experiment: str) -> list[Mapping[str, Any]]:
    return [c for c in results["claims"] if c["experiment"] == experiment]


def claim_table(results: Mapping[str, Any]) -> list[str]:
    """Markdown lines of the claims at a glance: a row per claim, a verdict per study."""
    present = [s for s in STUDIES if s in results["experiments"]]
    header = "| # | claim (source) | " + " | ".join(s.replace("/", ", ") for s in present) + " |"
    lines = [header, "|---|---|" + "---|" * len(present)]
    numbers = sorted({c["claim"] for c in results["claims"]})
    for number in numbers:
        row = [c for c in results["claims"] if c["claim"] == number]
        cells = []
        for experiment in present:
            match = [c for c in row if c["experiment"] == experiment]
            cells.append(_verdict(match[0]["passed"]) if match else "–")
        first = row[0]
        lines.append(
            f"| {number} | {first['statement']} ({first['source']}) | " + " | ".join(cells) + " |"
        )
    return lines


def _explain(claim: Mapping[str, Any], index: int, results: Mapping[str, Any]) -> str:
    """Why criterion ``index`` of ``claim`` failed, from the numbers."""
    experiment = claim["experiment"]
    summary = results["experiments"][experiment]
    methods = summary["methods"]
    dataset, settings = experiment.split("/")
    number = claim["claim"]
    ablation = results["experiments"].get(f"ablation/{dataset}")
    overlap = methods["overlap"]
    steep, shallow = methods["simple_steep"], methods["simple_shallow"]

    def ablation_text(metric: str, unit: str) -> str:
        if not ablation:
            return ""
        base = next((r for r in ablation if r["label"].startswith("paper")), ablation[0])
        single = [r for r in ablation if r["label"].startswith("+ ") and " + " not in r["label"]]
        if not single:
            return ""
        best = min(single, key=lambda r: r[metric]["mean"])
        return (
            f" The ablation (below) changes one thing at a time: of the single changes, "
            f"“{best['label'].removeprefix('+ ')}” lowers {metric} most, from "
            f"{base[metric]['mean']:.3g} to {best[metric]['mean']:.3g} {unit}; the project's "
            f"settings reach {ablation[-1][metric]['mean']:.3g} {unit}."
        )

    if number in (3, 5) and (number == 5 or index == 2):
        fit_rmse = overlap["fit_rmse"]["mean"]
        if fit_rmse < overlap["d_pos"]["mean"]:
            cause = (
                "so most of the deviation arises in joining: Eq. 19 concatenates weights that "
                "each piece learned under its own gate (0.5 at its end) and its own kernel "
                "normalisation, which no longer hold inside the joined primitive."
            )
        else:
            cause = "so the pieces themselves are learned no more accurately than that."
        return (
            f"With {settings} settings the overlap joining deviates "
            f"{overlap['d_pos']['mean']:.3g} mm at the junction (steep simple joining "
            f"{steep['d_pos']['mean']:.3g} mm, shallow {shallow['d_pos']['mean']:.3g} mm); its "
            f"pieces were learned to a training RMSE of {fit_rmse:.3g} mm, "
            + cause
            + ablation_text("d_pos", "mm")
        )
    if number == 3 and index in (0, 1):
        return (
            f"The overlap joining's speed at the junction differs from the target's by "
            f"{overlap['d_vel']['mean']:.3g} mm/s on average (simple: "
            f"{steep['d_vel']['mean']:.3g} / {shallow['d_vel']['mean']:.3g} mm/s)."
            + ablation_text("d_vel", "mm/s")
        )
    if number == 4:
        errors = overlap["end_point"]["error_at_end"]
        ratios = [x for x in overlap["end_point"]["xi_over_T"] if x is not None]
        late = sum(x > results["parameters"]["xi_fraction_of_T"] for x in ratios)
        return (
            f"In {late} of {len(errors)} cases (and {len(errors) - len(ratios)} never within "
            f"the rollout) the joined movement settles later: at T' it is still up to "
            f"{max(errors):.3g} mm from its goal (pieces learned to a training RMSE of "
            f"{overlap['fit_rmse']['mean']:.3g} mm), and after the gate closes (within 0.1 s "
            "at 100/s) the transformation system (α_z = 25/s) takes that long to bring it "
            "within 1 % of the movement's extent."
        )
    if number in (1, 2):
        gates = shallow["gate_at_junction"]
        median = sorted(gates)[len(gates) // 2]
        median_steep = sorted(steep["gate_at_junction"])[len(gates) // 2]
        return (
            "The decay rates are per sample, so what they do depends on how many samples a "
            f"piece has: here the phase at the junction is a median {median:.2g} (shallow) "
            f"and {median_steep:.2g} (steep). Steep simple joining misses by "
            f"{steep['d_pos']['mean']:.3g} mm and keeps a speed ratio of "
            f"{steep['speed_ratio']['mean']:.3g}; shallow misses by "
            f"{shallow['d_pos']['mean']:.3g} mm with a speed ratio of "
            f"{shallow['speed_ratio']['mean']:.3g}. See also the writing-speed sensitivity."
        )
    return "See the numbers above."


def claim_lines(results: Mapping[str, Any], experiment: str) -> list[str]:
    """Markdown lines of the claims checked on ``experiment``: each claim's verdict, each
    criterion's with its numbers, and why a failed one failed."""
    lines: list[str] = []
    for claim in _claims_for(results, experiment):
        lines.append(f"- Claim {claim['claim']}: {_verdict(claim['passed'])}")
        for index, criterion in enumerate(claim["criteria"]):
            mark = "pass" if criterion["passed"] else "FAIL"
            lines.append(f"    - {mark}: {criterion['text']} — {criterion['numbers']}")
            if not criterion["passed"]:
                lines.append(f"      *Why:* {_explain(claim, index, results)}")
    return lines
