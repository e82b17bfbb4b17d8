"""The source folders the linter tests check (never .venv, build/ or install/)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINT_PATHS = [str(ROOT / p) for p in ('pref_learning_ros', 'msg_adapters', 'test', 'benchmarks',
                                      'scripts', 'setup.py') if (ROOT / p).exists()]
