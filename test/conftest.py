"""Fixtures of every test: a private folder of session journals."""

import pytest


@pytest.fixture(autouse=True)
def _journal_folder(tmp_path_factory, monkeypatch):
    """Give each test its own ``$PREF_LEARNING_STATE``: learners journal by default."""
    monkeypatch.setenv('PREF_LEARNING_STATE', str(tmp_path_factory.mktemp('state')))
