"""The benchmark's conclusions as sentences, generated from the tests and never beyond them: the
family they are corrected in, the fixed-target claims, the pairs separated or not detected (with
the power the design had), and Friedman.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from gaitbench.analysis.power import PairPower, min_attainable_p
from gaitbench.analysis.significance import (
    FriedmanResult,
    PairedComparison,
    PosthocPair,
    TargetComparison,
    TargetStatus,
)
from gaitbench.analysis.stats import ALPHA


def _number(value: float, digits: int = 3) -> str:
    if math.isinf(value):
        return "∞"
    return f"{value:.{digits}g}"


def and_list(items: Sequence[str]) -> str:
    """``a, b and c``: names in a sentence."""
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def family_sentence(family: str, sizes: dict[str, int], tests: Sequence[Any], alpha: float) -> str:
    """The family the verdict's claims are corrected in, with its size."""
    kinds = {
        "Wilcoxon tests on the ranked value": sum(isinstance(t, PairedComparison) for t in tests),
        "exact McNemar tests on success": sum(
            isinstance(t, TargetComparison) and t.test == "success" for t in tests
        ),
        "Wilcoxon tests on censored runtimes": sum(
            isinstance(t, TargetComparison) and t.test == "runtime" for t in tests
        ),
        "Conover–Friedman post-hoc pairs": sum(isinstance(t, PosthocPair) for t in tests),
    }
    listed = ", ".join(
        f"{count} {kind if count != 1 else kind.replace('tests', 'test').replace('pairs', 'pair')}"
        for kind, count in kinds.items()
        if count
    )
    untested = sum(not np.isfinite(t.p) for t in tests)
    left_out = (
        f"; {untested} comparisons with nothing to test (equal on every seed) are left out"
        if untested
        else ""
    )
    if family == "all":
        return (
            f"**Family:** every pairwise comparison this report makes, over all its problems "
            f"({listed}): {_tests(sizes.get('all', 0))}, Holm-corrected together at α = {alpha}"
            f"{left_out}. Adding an optimiser or a problem adds tests to the family, so a claim "
            "can weaken; it is never corrected over fewer tests than the report holds."
        )
    per = ", ".join(f"{name}: {size}" for name, size in sizes.items())
    return (
        f"**Family: per problem** (as asked): Holm within each problem's tests ({per}; "
        f"{listed}) at α = {alpha}{left_out}. A claim here is not corrected for the other "
        "problems of the report."
    )


def _tests(n: int) -> str:
    return f"{n} test" + ("s" if n != 1 else "")


def _target_list(values: Sequence[float]) -> str:
    plural = "s" if len(values) > 1 else ""
    return f"target{plural} {and_list([_number(v) for v in values])}"


def _target_sentences(
    problem: str,
    statuses: Sequence[TargetStatus],
    tests: Sequence[TargetComparison],
    alpha: float,
    level: float,
) -> list[str]:
    sentences = []
    flat = [s.target for s in statuses if not s.discriminating]
    if flat:
        one = len(flat) == 1
        sentences.append(
            f"On **{problem}**, {_target_list(flat)} "
            f"{'discriminates' if one else 'discriminate'} nothing: every run reached "
            f"{'it' if one else 'them'} inside the shared generation 1, so "
            f"{'it names' if one else 'they name'} no winner."
        )
    partial = [s for s in statuses if s.discriminating and s.first_generation_seeds]
    for status in partial:
        sentences.append(
            f"At target {_number(status.target)} every optimiser reached it inside generation 1 "
            f"on {status.first_generation_seeds} of {status.seeds} seeds (ties in its tests)."
        )
    claims = []
    for test in tests:
        if not test.significant(alpha):
            continue
        better, worse = test.better
        counts = f"{max(test.a_better, test.b_better)} seeds to {min(test.a_better, test.b_better)}"
        if test.test == "success":
            claims.append(
                f"{better} reaches {_number(test.target)} on more seeds than {worse} ({counts}, "
                f"exact McNemar p_Holm = {test.p_holm:.3g})"
            )
        else:
            claims.append(
                f"{better} reaches {_number(test.target)} sooner than {worse} ({counts}, "
                f"Wilcoxon on runtimes censored at the budget, p_Holm = {test.p_holm:.3g})"
            )
    discriminating = [s.target for s in statuses if s.discriminating]
    if claims:
        sentences.append(f"Fixed target on **{problem}**: " + "; ".join(claims) + ".")
    elif discriminating:
        tested = [t for t in tests if np.isfinite(t.p_holm)]
        smallest = min((t.p_holm for t in tested), default=math.nan)
        tail = f" (smallest p_Holm {smallest:.3g})" if np.isfinite(smallest) else ""
        n = statuses[0].seeds
        if min_attainable_p(n) >= level:
            tail += (
                f", and none can be: with {n} seeds neither test's p can fall below "
                f"{min_attainable_p(n):.3g}, above α/m = {level:.3g}"
            )
        sentences.append(
            f"Fixed target on **{problem}**, {_target_list(discriminating)}: no optimiser is "
            f"detected to reach a target more often (exact McNemar) or sooner (Wilcoxon on "
            f"runtimes censored at the budget) than another{tail}; ERTs are descriptive only."
        )
    return sentences


def _pair_text(c: PairedComparison) -> str:
    better, worse = (c.a, c.b) if c.rank_biserial >= 0 else (c.b, c.a)
    return (
        f"{better} > {worse} (p_Holm = {c.p_holm:.3g}, r = {abs(c.rank_biserial):.2f}, "
        f"A = {max(c.a12, 1 - c.a12):.2f})"
    )


def _power_text(powers: Sequence[PairPower]) -> str:
    if not powers:
        return ""
    level = powers[0].level
    n = powers[0].n
    shown = sorted(powers, key=lambda p: -p.power)
    listed = ", ".join(f"{p.a} vs {p.b} {p.power:.2f}" for p in shown[:3])
    if len(shown) > 3:
        listed += f", the other {len(shown) - 3} ≤ {shown[3].power:.2f}"
    best = shown[0]
    needed = (
        f"; at the most powerful pair's differences 80 % power needs ≈ {int(best.seeds)} seeds"
        if np.isfinite(best.seeds)
        else "; 80 % power is out of reach within 400 seeds at their differences"
        if not np.isnan(best.seeds)
        else ""
    )
    return (
        f" (power of the Wilcoxon test against differences like the observed ones, resampled "
        f"at {n} seeds and α/m = {level:.3g}: {listed}{needed})"
    )


def _test_sentence(
    problem: str,
    comparisons: Sequence[PairedComparison],
    powers: Sequence[PairPower],
    alpha: float,
) -> str:
    significant = [c for c in comparisons if c.significant(alpha)]
    others = [c for c in comparisons if not c.significant(alpha)]
    n = comparisons[0].n if comparisons else 0
    head = f"Paired Wilcoxon on the ranked value on **{problem}** ({n} seeds): "
    parts = [_pair_text(c) for c in significant]
    of = {(p.a, p.b): p for p in powers}
    undetected = [of[(c.a, c.b)] for c in others if (c.a, c.b) in of]
    if others:
        pairs = (
            and_list([f"{c.a}–{c.b}" for c in others])
            if len(others) <= 3
            else (f"the other {len(others)} pairs" if significant else f"all {len(others)} pairs")
        )
        text = f"a difference is not detected for {pairs}"
        level = undetected[0].level if undetected else alpha
        if min_attainable_p(n) >= level:
            text += (
                f", and none can be: with {n} seeds the smallest attainable p is "
                f"{min_attainable_p(n):.3g}, not below α/m = {level:.3g}"
            )
        else:
            text += _power_text(undetected)
        parts.append(text)
    return head + "; ".join(parts) + "."


def _friedman_sentence(result: FriedmanResult, alpha: float) -> str:
    ranks = sorted(result.mean_ranks.items(), key=lambda item: item[1])
    text = (
        f"Friedman over all {result.blocks} (problem, seed) blocks: χ² = "
        f"{result.statistic:.3g}, p = {result.p:.3g}; mean ranks (1 = best) "
        + ", ".join(f"{name} {rank:.2f}" for name, rank in ranks)
    )
    names = result.names
    differing = [
        f"{a}–{b}"
        for i, a in enumerate(names)
        for b in names[i + 1 :]
        if float(result.posthoc.loc[a, b]) < alpha
    ]
    if result.p >= alpha:
        return text + ": a difference in ranks is not detected."
    if differing:
        return (
            text
            + f"; the Conover post-hoc test (Holm, in the family) separates {and_list(differing)}."
        )
    return text + "; no pair is separated by the Conover post-hoc test (Holm, in the family)."


def verdict_paragraphs(
    statuses: Sequence[TargetStatus],
    target_comparisons: Sequence[TargetComparison],
    comparisons: Sequence[PairedComparison],
    powers: Sequence[PairPower],
    friedman_result: FriedmanResult | None,
    family: str,
    levels: dict[str, float],
    alpha: float = ALPHA,
) -> str:
    """The benchmark's conclusions as Markdown paragraphs, each claim a test of the family
    that rejected (``family`` is its sentence, ``levels`` each problem's α/m): per problem
    the fixed-target claims, the pairs the tests separate on the ranked value and, for the
    others, "not detected" with the power the design had; then Friedman. Nothing else."""
    problems = list(dict.fromkeys([s.problem for s in statuses] + [c.problem for c in comparisons]))
    paragraphs = [family] if family else []
    for problem in problems:
        sentences = _target_sentences(
            problem,
            [s for s in statuses if s.problem == problem],
            [t for t in target_comparisons if t.problem == problem],
            alpha,
            levels.get(problem, alpha),
        )
        pairs = [c for c in comparisons if c.problem == problem]
        if pairs:
            sentences.append(
                _test_sentence(problem, pairs, [p for p in powers if p.problem == problem], alpha)
            )
        if sentences:
            paragraphs.append(" ".join(sentences))
    if friedman_result is not None:
        paragraphs.append(_friedman_sentence(friedman_result, alpha))
    return "\n\n".join(paragraphs)
