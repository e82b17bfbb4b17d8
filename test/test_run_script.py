"""``./run``: a job it does not know is a one-line usage error with exit 2."""

import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parent.parent


def test_an_unknown_job_is_one_line_exit_2():
    proc = subprocess.run(['bash', str(ROOT / 'run'), 'nosuch'], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.startswith('usage: ./run {') and proc.stderr.count('\n') == 1


def test_a_bad_option_of_bench_is_a_usage_error_exit_2():
    proc = subprocess.run(['bash', str(ROOT / 'run'), 'bench', '--nosuch'], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 2 and 'Traceback' not in proc.stderr
    assert proc.stderr.splitlines()[-1].endswith('error: unrecognized arguments: --nosuch')


def test_the_test_job_installs_chromium_in_one_place_and_ci_only_calls_it():
    run = (ROOT / 'run').read_text()
    job = run.split('\n  test)', 1)[1].split(';;', 1)[0]
    assert 'bash scripts/ensure_chromium.sh' in job, './run test must see to chromium'
    ci = (ROOT / '.ci' / 'run').read_text()
    assert 'apt-get' not in ci and 'chromium' not in ci.replace('installs chromium', ''), \
        'the chromium install lives in scripts/ensure_chromium.sh only'


def ensure(**env):
    import os
    return subprocess.run(['/bin/bash', str(ROOT / 'scripts' / 'ensure_chromium.sh')],
                          capture_output=True, text=True, timeout=60,
                          env={**os.environ, **env})


def test_without_chromium_it_says_in_one_line_why_the_browser_tests_skip(tmp_path):
    missing = str(tmp_path / 'no-chromium')
    for env, why in (({'PREF_LEARNING_CHROMIUM': missing}, '(PREF_LEARNING_CHROMIUM) is missing'),
                     ({'PREF_LEARNING_CHROMIUM': missing, 'PREF_LEARNING_NO_INSTALL': '1'},
                      'PREF_LEARNING_NO_INSTALL=1')):
        proc = ensure(**env)
        assert proc.returncode == 0 and proc.stdout == ''
        assert proc.stderr.count('\n') == 1 and why in proc.stderr, proc.stderr
        assert 'the browser tests will skip' in proc.stderr


def test_with_chromium_it_says_nothing(tmp_path):
    fake = tmp_path / 'chromium'
    fake.write_text('#!/bin/sh\n')
    fake.chmod(0o755)
    proc = ensure(PREF_LEARNING_CHROMIUM=str(fake))
    assert (proc.returncode, proc.stdout, proc.stderr) == (0, '', '')
