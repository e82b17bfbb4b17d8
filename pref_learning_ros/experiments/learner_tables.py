"""
Figures and tables of the learner study (``learner_study``): pure functions over run records.

A cell's figures: per-question median and mean path error, the first question from which the
median stays 0, final median/mean, mean easiness, questions to converge (the first question
from which a run's path error stays 0, or ≤ 0.01; ``K + 1`` if it never does) and, for
learners with a stopping figure, the stopping-rule table. ``add_tests`` puts two-sided
Mann–Whitney p-values of the final path error against Entropy and the paper's Regret on the
same users.
"""

from __future__ import annotations

import json
from pathlib import Path as FsPath
from typing import Any, Optional, Sequence

import numpy as np
from scipy import stats

TAUS = (0.1, 0.05, 0.02, 0.01)


def median_zero_from(medians: Sequence[float]) -> int | None:
    """Return the first question k (1-based) from which every median is 0, or None."""
    k = None
    for i, m in enumerate(medians):
        if m > 0:
            k = None
        elif k is None:
            k = i + 1
    return k


def questions_to_converge(errors: np.ndarray, tol: float = 0.0) -> np.ndarray:
    """Per run, the first k from which the path error stays ≤ tol (``K + 1`` if never)."""
    zero = errors <= tol
    # stays zero from k: the suffix of zeros
    suffix = np.flip(np.cumprod(np.flip(zero, axis=1), axis=1), axis=1).astype(bool)
    k_any = suffix.any(axis=1)
    first = np.argmax(suffix, axis=1) + 1
    return np.where(k_any, first, errors.shape[1] + 1)


def stopping_table(errors: np.ndarray, figure: np.ndarray, taus: Sequence[float] = TAUS
                   ) -> list[dict[str, Any]]:
    """
    For each τ: stop each run at the first k with stopping figure < τ; how often is the error > τ.

    Returns per τ the share of runs that stopped, the mean stop question among them, and the
    share of stopped runs whose path error at the stop exceeds τ (what the threshold fails).
    """
    rows = []
    for tau in taus:
        below = figure < tau
        stopped = below.any(axis=1)
        k = np.argmax(below, axis=1)
        err = errors[np.arange(len(errors)), k]
        n = int(stopped.sum())
        rows.append({'tau': tau, 'stopped_share': float(stopped.mean()),
                     'mean_stop_question': float(k[stopped].mean() + 1) if n else None,
                     'error_above_tau_share': float((err[stopped] > tau).mean()) if n else None,
                     'mean_error_at_stop': float(err[stopped].mean()) if n else None})
    return rows


def summarise_cell(recs: list[dict[str, Any]]) -> dict[str, Any]:
    """Return the figures of one cell's records."""
    pe = np.array([r['path_error'] for r in recs], dtype=float)
    med, mean = np.median(pe, axis=0), pe.mean(axis=0)
    conv = questions_to_converge(pe)
    out = {'median': med.tolist(), 'mean': mean.tolist(), 'final_median': float(med[-1]),
           'final_mean': float(mean[-1]), 'median_zero_from': median_zero_from(med),
           'easiness': float(np.mean([r['easiness'] for r in recs])),
           'converge_mean': float(conv.mean()), 'converge_median': float(np.median(conv)),
           'converge01_mean': float(questions_to_converge(pe, 0.01).mean()),
           'same_answers': int(sum(r['answers'].count('=') for r in recs))}
    if 'open_regret' in recs[0]:
        out['stopping'] = stopping_table(pe, np.array([r['open_regret'] for r in recs]))
    return out


def _final(cache: FsPath, key: str) -> np.ndarray | None:
    path = cache / f'{key}.json'
    if not path.exists():
        return None
    return np.array([r['path_error'][-1] for r in json.loads(path.read_text())], dtype=float)


def mann_whitney(a: np.ndarray, b: np.ndarray) -> float:
    """Two-sided Mann–Whitney p-value (1 for two identical constant samples)."""
    if np.all(a == a[0]) and np.all(b == a[0]):
        return 1.0
    return float(stats.mannwhitneyu(a, b, alternative='two-sided').pvalue)


def add_tests(results: dict[str, Any], cache: FsPath, cells: Sequence[Any]) -> None:
    """Add ``p_vs_entropy`` / ``p_vs_regret`` (final path error) to every computed cell."""
    by_cond = {(c.env, c.temperature, c.indifference, c.method): c for c in cells}
    for row in results['cells']:
        mine = _final(cache, by_cond[(row['env'], row['temperature'], row['indifference'],
                                      row['method'])].key)
        for ref in ('entropy', 'regret'):
            other = by_cond.get((row['env'], row['temperature'], row['indifference'], ref))
            theirs = None if other is None else _final(cache, other.key)
            row[f'p_vs_{ref}'] = (None if mine is None or theirs is None or ref == row['method']
                                  else mann_whitney(mine, theirs))


def _p(x: Any) -> str:
    return '—' if x is None else f'{x:.2g}'


def _f(x: Any, nd: int = 4) -> str:
    if x is None:
        return '—'
    if isinstance(x, float):
        return f'{x:.{nd}g}' if abs(x) < 1e-3 and x != 0 else f'{x:.{nd}f}'.rstrip('0').rstrip('.')
    return str(x)


def ablation_table(cells: list[dict[str, Any]]) -> list[str]:
    lines = ['| env | method | median 0 from k | final median | final mean | easiness | '
             'p vs Entropy | p vs Regret |', '|---|---|---|---|---|---|---|---|']
    for c in cells:
        lines.append(f"| {c['env']} | `{c['method']}` | {_f(c['median_zero_from'])} | "
                     f"{_f(c['final_median'])} | {_f(c['final_mean'])} | {_f(c['easiness'], 3)} | "
                     f"{_p(c['p_vs_entropy'])} | {_p(c['p_vs_regret'])} |")
    return lines


def robustness_table(cells: list[dict[str, Any]]) -> list[str]:
    lines = ['| env | user T | method | final median | final mean | p vs Entropy | p vs Regret |',
             '|---|---|---|---|---|---|---|']
    for c in cells:
        lines.append(f"| {c['env']} | {c['temperature']:g} | `{c['method']}` | "
                     f"{_f(c['final_median'])} | {_f(c['final_mean'])} | "
                     f"{_p(c['p_vs_entropy'])} | {_p(c['p_vs_regret'])} |")
    return lines


def equal_table(cells: list[dict[str, Any]], base: dict[tuple, dict[str, Any]]) -> list[str]:
    lines = ['| env | δ | method | "same" answers | questions to error 0: mean (δ = 0) | '
             'median (δ = 0) | to error ≤ 0.01: mean (δ = 0) | final mean (δ = 0) |',
             '|---|---|---|---|---|---|---|---|']
    for c in cells:
        b = base.get((c['env'], c['method']), {})
        lines.append(f"| {c['env']} | {c['indifference']:g} | `{c['method']}` | "
                     f"{c['same_answers']} | {_f(c['converge_mean'], 3)} "
                     f"({_f(b.get('converge_mean'), 3)}) | {_f(c['converge_median'])} "
                     f"({_f(b.get('converge_median'))}) | {_f(c['converge01_mean'], 3)} "
                     f"({_f(b.get('converge01_mean'), 3)}) | {_f(c['final_mean'])} "
                     f"({_f(b.get('final_mean'))}) |")
    return lines


def stopping_lines(cells: list[dict[str, Any]]) -> list[str]:
    lines = ['| env | τ | runs that stopped | mean stop question | stopped with error > τ | '
             'mean error at stop |', '|---|---|---|---|---|---|']
    for c in cells:
        for s in c.get('stopping', []):
            lines.append(f"| {c['env']} | {s['tau']:g} | {_f(s['stopped_share'], 3)} | "
                         f"{_f(s['mean_stop_question'], 3)} | {_f(s['error_above_tau_share'], 3)} "
                         f"| {_f(s['mean_error_at_stop'])} |")
    return lines


def reproduction_rows(doc: dict[str, Any], ablations: Optional[dict[str, Any]] = None
                      ) -> list[dict[str, Any]]:
    """
    Return the reproduction's per-method figures (``reports/reproduction/results.json``).

    ``ablations``: its ``ablations.json``, whose methods are added. Same seed, runs and users
    as the study, so they stand for cells too costly to recompute here (Driver's MH learners);
    only per-run tests need the study's own records.
    """
    rows = []
    extra = (ablations or {}).get('environments', {})
    for env, v in doc.get('environments', {}).items():
        named = {**v.get('summary', {}), **extra.get(env, {}).get('ablations', {})}
        for method, s in named.items():
            pe = s['path_error']
            rows.append({'env': env, 'method': method,
                         'median_zero_from': median_zero_from(pe['median']),
                         'final_median': float(pe['median'][-1]),
                         'final_mean': float(pe['mean'][-1]),
                         'easiness': float(s['easiness_mean'])})
    return rows


def reproduction_table(rows: list[dict[str, Any]]) -> list[str]:
    lines = ['| env | method | median 0 from k | final median | final mean | easiness |',
             '|---|---|---|---|---|---|']
    for c in rows:
        lines.append(f"| {c['env']} | `{c['method']}` | {_f(c['median_zero_from'])} | "
                     f"{_f(c['final_median'])} | {_f(c['final_mean'])} | "
                     f"{_f(c['easiness'], 3)} |")
    return lines


def render_report(results: dict[str, Any]) -> str:
    """Return ``report.md``: the ablation, robustness, equal-answer and stopping tables."""
    envs = ('mobile-s', 'driver', 'extended-driver')

    def order(c: dict[str, Any]) -> tuple:
        env = envs.index(c['env']) if c['env'] in envs else 9
        return (env, c['temperature'], c['indifference'], c['method'])

    cells = sorted(results['cells'], key=order)
    main = [c for c in cells if c['temperature'] == 1.0 and c['indifference'] == 0.0]
    robust = [c for c in cells if c['temperature'] != 1.0]
    equal = [c for c in cells if c['indifference'] > 0]
    base = {(c['env'], c['method']): c for c in main}
    default = [c for c in main if c['method'] == results['default_method']]
    out = ['# Learner study (issue 12)', '',
           f"{results['runs']} runs × 10 questions, seed 0, the same users (`run_streams`) for "
           f"every method; default learner `{results['default_method']}`. Path error is the "
           'min-normalised error of the path the learner would drive after each answer; '
           'p-values are two-sided Mann–Whitney tests of the final path error on the same users.',
           '', '## Ablation (user temperature 1, no "same" answers)', '', *ablation_table(main),
           '', '## Robustness (user temperature not told to the learner)', '',
           *robustness_table(robust), '',
           '## Equal answers (the user says "same" when |Δu| < δ)', '',
           *equal_table(equal, base), '',
           f"## Stopping rule of `{results['default_method']}` (temperature 1)", '',
           "The stopping figure is the posterior expected excess regret of the learner's path. "
           'Each run stops at its first question with figure < τ.', '',
           *stopping_lines(default), '']
    if results.get('reproduction'):
        out += ["## The paper's methods in the reproduction (same seed, runs and users)", '',
                'From `reports/reproduction/results.json`: the reference for cells the study '
                'did not recompute (the MH learners on Driver and Extended Driver cost '
                'hours of CPU on this machine).', '',
                *reproduction_table(results['reproduction']), '']
    return '\n'.join(out)
