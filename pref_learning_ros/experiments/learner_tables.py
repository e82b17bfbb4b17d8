"""
Figures and tables of the learner study (``learner_study``): pure functions over run records.

A cell's figures: per-question median and mean path error, the first question from which the
median stays 0, final median/mean, mean easiness, questions to converge (the first question
from which a run's path error stays 0, or ≤ 0.01; ``K + 1`` if it never does) and, for
learners with a stopping figure, the stopping-rule tables (the expected-regret figure of
issue 12, and the promise of issue 23: P(path error > τ) < 0.1). ``add_tests`` puts two-sided
Mann–Whitney p-values of the final path error against the default learner, Entropy and the
paper's Regret on the same users.
"""

from __future__ import annotations

import json
from pathlib import Path as FsPath
from typing import Any, Optional, Sequence

import numpy as np
from pref_learning_ros.core.lookahead_model import STOP_CHANCE, STOP_TAUS
from scipy import stats

TAUS = (0.1, 0.05, 0.02, 0.01)
REFERENCES = ('regret', 'entropy', 'sample-regret')     # what the default is tested against
HELD_OUT_FROM = 100      # the stop's γ was chosen on runs 0–99; runs from here are held out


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
    if 'exceed' in recs[0]:
        exceed = np.array([r['exceed'] for r in recs], dtype=float)
        out['promise'] = promise_table(pe, exceed)
        held = np.array([r.get('run', k) >= HELD_OUT_FROM for k, r in enumerate(recs)])
        if held.any():
            out['promise_held_out'] = promise_table(pe[held], exceed[held])
    return out


def promise_table(errors: np.ndarray, exceed: np.ndarray, taus: Sequence[float] = STOP_TAUS,
                  chance: float = STOP_CHANCE) -> list[dict[str, Any]]:
    """
    Return the learner's stop at each τ: the first k with P(path error > τ) < ``chance``.

    ``exceed`` is (runs, K, len(taus)), the posterior probabilities the runs recorded. The
    promise holds at τ when at most ``chance`` of the stopped runs end with an error above τ.
    """
    rows = []
    for i, tau in enumerate(taus):
        (row,) = stopping_table(errors, exceed[:, :, i] / chance * tau, (tau,))
        share = row['error_above_tau_share']
        rows.append({**row, 'holds': None if share is None else bool(share <= chance)})
    return rows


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


def _user_key(c: Any) -> tuple:
    get = c.get if isinstance(c, dict) else (lambda k, d=None: getattr(c, k, d))
    return (get('env'), get('user_model', 'logistic'), get('temperature'), get('p'),
            get('indifference'))


def add_tests(results: dict[str, Any], cache: FsPath, cells: Sequence[Any]) -> None:
    """
    Add Mann–Whitney p-values of the final path error, on the same users, to every cell.

    ``p_vs_entropy`` / ``p_vs_regret`` against those methods, and ``p_vs_default`` against the
    default learner (``results['default_method']``), each None where either cell is missing.
    """
    by_cond = {(_user_key(c), c.method): c for c in cells}
    finals: dict[str, Optional[np.ndarray]] = {}

    def final(user: tuple, method: str) -> Optional[np.ndarray]:
        cell = by_cond.get((user, method))
        if cell is None:
            return None
        if cell.key not in finals:
            finals[cell.key] = _final(cache, cell.key)
        return finals[cell.key]

    for row in results['cells']:
        user = _user_key(row)
        mine = final(user, row['method'])
        for label, ref in (('entropy', 'entropy'), ('regret', 'regret'),
                           ('default', results['default_method'])):
            theirs = final(user, ref)
            row[f'p_vs_{label}'] = (None if mine is None or theirs is None
                                    or ref == row['method'] else mann_whitney(mine, theirs))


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


def verdict(rows: list[dict[str, Any]], default: str, figure: str) -> str:
    """
    Return how the default does on ``figure`` (final_mean / final_median) among ``rows``.

    ``best`` (lowest, or equal to the lowest), ``tied`` (a lower method, but Mann–Whitney
    p ≥ 0.05 of the two) or ``worse``, with the lowest method's figure and p.
    """
    mine = next((r for r in rows if r['method'] == default), None)
    others = [r for r in rows if r['method'] != default]
    if mine is None or not others:
        return '—'
    best = min(others, key=lambda r: r[figure])
    missing = [m for m in REFERENCES if m not in {r['method'] for r in others}]
    among = f" (of the computed: {', '.join(r['method'] for r in others)})" if missing else ''
    if mine[figure] <= best[figure]:
        return 'best' + among
    p = best.get('p_vs_default')
    word = 'tied' if p is not None and p >= 0.05 else 'worse'
    return f"{word}: `{best['method']}` {_f(best[figure])}, p = {_p(p)}{among}"


def main_tables(cells: list[dict[str, Any]], default: str) -> list[str]:
    """Per environment: every user × method, and the default's verdict on mean and median."""
    out: list[str] = []
    head = ['| user | method | median 0 from k | median at 10 | mean at 10 | easiness | '
            'p vs default |', '|---|---|---|---|---|---|---|']
    for env in dict.fromkeys(c['env'] for c in cells):
        mine = [c for c in cells if c['env'] == env]
        out += [f'### {env}', '', *head]
        verdicts = []
        for user in dict.fromkeys(c['user'] for c in mine):
            rows = sorted((c for c in mine if c['user'] == user),
                          key=lambda c: (c['method'] != default, c['method']))
            for c in rows:
                out.append(f"| {user} | `{c['method']}` | {_f(c['median_zero_from'])} | "
                           f"{_f(c['final_median'])} | {_f(c['final_mean'])} | "
                           f"{_f(c['easiness'], 3)} | {_p(c.get('p_vs_default'))} |")
            verdicts.append(f"| {user} | {verdict(rows, default, 'final_median')} | "
                            f"{verdict(rows, default, 'final_mean')} |")
        out += ['', f'The default (`{default}`) at question 10:', '',
                '| user | median | mean |', '|---|---|---|', *verdicts, '']
    return out


def promise_lines(cells: list[dict[str, Any]]) -> list[str]:
    lines = ['| env | user | τ | runs that stopped | mean stop question | '
             'stopped with error > τ | promise (≤ 0.1) | held-out runs 100–199: stopped, '
             'error > τ |', '|---|---|---|---|---|---|---|---|']
    word = {None: '—', True: 'holds', False: '**fails**'}
    for c in cells:
        held = c.get('promise_held_out') or [{}] * len(c.get('promise', []))
        for s, h in zip(c.get('promise', []), held):
            lines.append(f"| {c['env']} | {c['user']} | {s['tau']:g} | "
                         f"{_f(s['stopped_share'], 3)} | {_f(s['mean_stop_question'], 3)} | "
                         f"{_f(s['error_above_tau_share'], 3)} | {word[s['holds']]} | "
                         f"{_f(h.get('stopped_share'), 3)}, "
                         f"{_f(h.get('error_above_tau_share'), 3)} ({word[h.get('holds')]}) |")
    return lines


def _gamma(method: str) -> str:
    from pref_learning_ros.core.lookahead import VARIANTS
    st = VARIANTS.get(method)
    return '—' if st is None else f'{st.stop_temper:g}'


def render_report(results: dict[str, Any]) -> str:
    """Return ``report.md``: default against the references per user, stop, variants."""
    envs = ('mobile-s', 'driver', 'extended-driver')
    default = results['default_method']

    def order(c: dict[str, Any]) -> tuple:
        env = envs.index(c['env']) if c['env'] in envs else 9
        return (env, c.get('user_model', 'logistic'), c['temperature'], c.get('p') or 0.0,
                c['indifference'], c['method'])

    cells = sorted(results['cells'], key=order)
    main = [c for c in cells if c['method'] in (default,) + REFERENCES]
    variants = [c for c in cells if c['method'] not in (default,) + REFERENCES]
    base = [c for c in cells if c.get('user_model', 'logistic') == 'logistic'
            and c['temperature'] == 1.0 and c['indifference'] == 0.0]
    ablation = [c for c in base if c in variants or c['method'] in (default,) + REFERENCES]
    out = ['# Learner study (issues 12 and 23)', '',
           f"{results['runs']} runs × 10 questions, seed 0, the same users (`run_streams`) for "
           f"every method; default learner `{default}`, never told the user's model. Path "
           'error is the min-normalised error of the path the learner would drive after each '
           'answer; p-values are two-sided Mann–Whitney tests of the final path error on the '
           'same users. A p-step user at p gives the Regret learner that p.', '',
           "## The default against the paper's Regret, Entropy and sample-regret", '',
           *main_tables(main, default),
           f'## The stop of `{default}`: P(path error > τ) < 0.1', '',
           "Each run stops at its first question at which the stop's belief (the posterior "
           f"with the answers' evidence × γ = {_gamma(default)}, over weights, temperatures "
           'and lapse rates) gives a chance below 0.1 that the path error exceeds τ; the '
           'promise holds where at most 10 % of the stopped runs end above τ. γ was chosen on '
           'Mobile-S runs 0–99; runs 100–199 are held out.', '',
           *promise_lines([c for c in cells if c['method'] == default]), '']
    if any(c in variants for c in ablation):
        out += ["## Ablation: the study's lookahead variants (logistic T = 1)", '',
                *ablation_table(ablation), '']
    if results.get('reproduction'):
        out += ["## The paper's methods in the reproduction (same seed, runs and users)", '',
                'From `reports/reproduction/results.json`.', '',
                *reproduction_table(results['reproduction']), '']
    return '\n'.join(out)
