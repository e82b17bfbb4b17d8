"""``./run``: a job it does not know is a one-line usage error with exit 2."""

import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parent.parent


def test_an_unknown_job_is_one_line_exit_2():
    proc = subprocess.run(['bash', str(ROOT / 'run'), 'nosuch'], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.startswith('usage: ./run {') and proc.stderr.count('\n') == 1
