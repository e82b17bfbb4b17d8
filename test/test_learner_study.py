"""Tests of the learner study's pieces: bank memo, figures, stopping table, report."""

import json

import numpy as np
from pref_learning_ros.core.methods import STUDY_METHODS
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.learner_study import (Cell, cell_config, cell_records,
                                                         memoise_banks, plan,
                                                         reproduction_records, run_study)
from pref_learning_ros.experiments.learner_tables import (median_zero_from, promise_table,
                                                          questions_to_converge,
                                                          stopping_table, verdict)
from pref_learning_ros.experiments.reproduce import reproduce
from pref_learning_ros.experiments.simulation import run_once, SimulationConfig


def test_memoised_banks_give_the_same_runs():
    cfg = SimulationConfig(method='lookahead', iterations=3)
    plain = [run_once(load_scenario('mobile-s'), cfg, r) for r in (0, 1)]
    memo = memoise_banks(load_scenario('mobile-s'))
    twice = [run_once(memo, cfg, r) for r in (0, 1, 0, 1)]
    assert len(memo._bank_memo) == 2
    for a, b in zip(plain + plain, twice):
        assert a['queries'] == b['queries'] and a['path_error'] == b['path_error']


def test_figures_by_hand():
    assert median_zero_from([0.3, 0.0, 0.1, 0.0, 0.0]) == 4
    assert median_zero_from([0.3, 0.1]) is None
    err = np.array([[0.2, 0.0, 0.0], [0.0, 0.1, 0.0], [0.1, 0.1, 0.1]])
    np.testing.assert_array_equal(questions_to_converge(err), [2, 3, 4])
    np.testing.assert_array_equal(questions_to_converge(err, 0.1), [2, 1, 1])
    fig = np.array([[0.5, 0.04, 0.01], [0.2, 0.2, 0.2], [0.01, 0.5, 0.5]])
    err = np.array([[0.3, 0.06, 0.0], [0.1, 0.1, 0.1], [0.0, 0.0, 0.0]])
    (row,) = stopping_table(err, fig, taus=(0.05,))
    # run 0 stops at k = 2 with error 0.06 > τ; run 2 at k = 1 with 0; run 1 never stops
    assert row['stopped_share'] == 2 / 3 and row['mean_stop_question'] == 1.5
    assert row['error_above_tau_share'] == 0.5 and row['mean_error_at_stop'] == 0.03


def test_plan_orders_by_value_and_keeps_every_cell_once():
    cells = plan(['mobile-s', 'driver', 'extended-driver'])
    assert len({c.key for c in cells}) == len(cells) == 3 * 7 * 4
    late = Cell('mobile-s', 'entropy', temperature=3.0)
    assert cells.index(Cell('mobile-s', 'lookahead')) < cells.index(late)
    assert cells.index(Cell('driver', 'lookahead')) < cells.index(Cell('driver', 'entropy'))
    assert cells.index(Cell('mobile-s', 'entropy')) < cells.index(Cell('driver', 'lookahead'))
    users = {c.user for c in cells if c.env == 'mobile-s'}
    assert users == {'logistic T=0.3', 'logistic T=1', 'logistic T=3', 'pstep p=0.85',
                     'pstep p=0.7', 'deterministic', 'same δ=5'}
    wide = plan(['mobile-s'], variants=True)
    assert {c.method for c in wide} - {c.method for c in cells} == set(STUDY_METHODS)
    assert all(c.user == 'logistic T=1' for c in wide if c.method in STUDY_METHODS)


def test_pstep_cell_gives_the_user_its_p():
    cfg = cell_config(Cell('mobile-s', 'regret', user_model='pstep', p=0.7))
    assert (cfg.user_model, cfg.p) == ('pstep', 0.7)


def test_tiny_study_writes_report_and_json(tmp_path):
    res = run_study(['mobile-s'], tmp_path, runs=2, methods=['regret', 'lookahead'],
                    log=lambda s: None)
    doc = json.loads((tmp_path / 'results.json').read_text())
    assert doc['cells'] == json.loads(json.dumps(res['cells']))
    assert len(doc['cells']) == 14 and doc['default_method'] == 'lookahead'
    report = (tmp_path / 'report.md').read_text()
    for label in ('### mobile-s', '| logistic T=1 | `lookahead` |', '| pstep p=0.7 | `regret` |',
                  '| same δ=5 | `lookahead` |', 'The stop of `lookahead`',
                  '| mobile-s | deterministic | 0.05 |'):
        assert label in report
    look = [c for c in doc['cells'] if c['method'] == 'lookahead' and c['user'] == 'pstep p=0.85']
    (look,) = look
    assert look['p_vs_regret'] is not None and look['p_vs_default'] is None
    assert len(look['median']) == 10 and [s['tau'] for s in look['promise']] == [0.1, 0.05, 0.02]
    reg = [c for c in doc['cells'] if c['method'] == 'regret' and c['user'] == 'pstep p=0.85']
    assert reg[0]['p_vs_default'] == look['p_vs_regret']


def test_promise_table_and_verdict_by_hand():
    err = np.array([[0.3, 0.06, 0.0], [0.1, 0.1, 0.1], [0.0, 0.0, 0.0]])
    exceed = np.zeros((3, 3, 1))
    exceed[0, :, 0] = [0.5, 0.05, 0.0]          # stops at question 2, error 0.06 > 0.05
    exceed[1, :, 0] = 0.2                        # never stops
    exceed[2, :, 0] = [0.09, 0.5, 0.5]          # stops at question 1 with error 0
    (row,) = promise_table(err, exceed, taus=(0.05,))
    assert row['stopped_share'] == 2 / 3 and row['error_above_tau_share'] == 0.5
    assert row['holds'] is False and row['mean_stop_question'] == 1.5
    rows = [{'method': 'lookahead', 'final_mean': 0.02, 'final_median': 0.0},
            {'method': 'regret', 'final_mean': 0.01, 'final_median': 0.0, 'p_vs_default': 0.2},
            {'method': 'entropy', 'final_mean': 0.03, 'final_median': 0.01,
             'p_vs_default': 0.001}]
    assert verdict(rows, 'lookahead', 'final_median') == \
        'best (of the computed: regret, entropy)'          # sample-regret missing: said
    rows.append({'method': 'sample-regret', 'final_mean': 0.05, 'final_median': 0.0,
                 'p_vs_default': 0.3})
    assert verdict(rows, 'lookahead', 'final_median') == 'best'
    assert verdict(rows, 'lookahead', 'final_mean') == 'tied: `regret` 0.01, p = 0.2'
    rows[1]['p_vs_default'] = 0.01
    assert verdict(rows, 'lookahead', 'final_mean').startswith('worse: `regret`')


def test_cells_configured_like_the_reproduction_take_its_records(tmp_path):
    """The same run_once calls on the same users: borrowed records equal computed ones."""
    rep = tmp_path / 'rep'
    reproduce(rep, quick=True, envs=['mobile-s'], jobs=1, ablations=True)
    shared = reproduction_records(rep / 'cache', ['mobile-s'], quick=True)
    assert {cfg.method for env, cfg in shared} == {'regret', 'entropy', 'sample-regret',
                                                   'random'}
    scen = load_scenario('mobile-s')
    for method in ('regret', 'entropy'):
        cell = Cell('mobile-s', method, runs=6, iterations=3)
        borrowed = shared[('mobile-s', cell_config(cell))]
        logged = []
        got = cell_records(scen, cell, tmp_path / 'study', log=logged.append,
                           borrowed=borrowed)
        assert "taken from the reproduction's cache" in logged[0]
        fresh = cell_records(scen, cell, tmp_path / 'fresh', log=logged.append)
        assert got == fresh and logged[1].endswith('6 runs computed')
        assert cell_records(scen, cell, tmp_path / 'study', log=logged.append) == got
    # a cell the reproduction did not run (another temperature) finds nothing to borrow
    hot = Cell('mobile-s', 'regret', temperature=3.0, runs=6, iterations=3)
    assert ('mobile-s', cell_config(hot)) not in shared


def test_a_cell_with_indifference_gives_same_answers(tmp_path):
    """δ reaches the simulated user (not run_once's ``derived`` flag): a huge δ, all "same"."""
    cell = Cell('mobile-s', 'regret', indifference=1e9, runs=2, iterations=3)
    recs = cell_records(load_scenario('mobile-s'), cell, tmp_path, log=lambda s: None)
    assert [r['answers'] for r in recs] == [['=', '=', '='], ['=', '=', '=']]
