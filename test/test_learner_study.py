"""Tests of the learner study's pieces: bank memo, figures, stopping table, report."""

import json

import numpy as np
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.learner_study import (Cell, cell_config, cell_records,
                                                         memoise_banks, plan,
                                                         reproduction_records, run_study)
from pref_learning_ros.experiments.learner_tables import (median_zero_from,
                                                          questions_to_converge,
                                                          stopping_table)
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
    assert len({c.key for c in cells}) == len(cells)
    late = Cell('mobile-s', 'entropy', temperature=3.0)
    assert cells.index(Cell('mobile-s', 'lookahead')) < cells.index(late)
    assert cells.index(Cell('driver', 'lookahead')) < cells.index(Cell('driver', 'entropy'))


def test_tiny_study_writes_report_and_json(tmp_path):
    res = run_study(['mobile-s'], tmp_path, runs=2, methods=['regret', 'lookahead', 'entropy'],
                    log=lambda s: None)
    doc = json.loads((tmp_path / 'results.json').read_text())
    assert doc['cells'] == json.loads(json.dumps(res['cells']))
    report = (tmp_path / 'report.md').read_text()
    assert '| mobile-s | `lookahead` |' in report and 'Stopping rule' in report
    look = [c for c in doc['cells'] if c['method'] == 'lookahead' and c['temperature'] == 1.0
            and c['indifference'] == 0.0][0]
    assert look['p_vs_regret'] is not None and len(look['median']) == 10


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
