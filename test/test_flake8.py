"""
flake8 (ament's settings) over every source folder, in a Python process of its own.

flake8 forks worker processes; forked from a pytest worker that has already run ROS tests (DDS
threads alive), they can deadlock or crash, so the check runs in a fresh interpreter.
"""

import subprocess
import sys

from lint_paths import LINT_PATHS
import pytest

RUN = ('import sys\n'
       'from ament_flake8.main import main_with_errors\n'
       'rc, errors = main_with_errors(argv=sys.argv[1:])\n'
       'print(f"{len(errors)} errors")\n'
       'sys.exit(rc)\n')


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    pytest.importorskip('ament_flake8.main')
    done = subprocess.run([sys.executable, '-c', RUN, *LINT_PATHS], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, 'flake8 found code style errors / warnings:\n' + done.stdout \
        + done.stderr
