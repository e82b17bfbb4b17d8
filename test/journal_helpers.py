"""Write journals by hand for tests: checksummed records in a chain, and their ack mark."""

import json

from pref_learning_ros.core.journal import FORMAT, mark_path, VERSION
from pref_learning_ros.core.journal_file import Mark, record


def write_journal(path, docs, ident=None, acked=None):
    """Write a version-3 journal of ``docs`` (dicts) after a header; mark ``acked`` (all)."""
    from test_journal import ID
    header = {'format': FORMAT, 'version': VERSION, **(ident or ID)}
    data, chain, chains = b'', '', []
    for doc in [header] + list(docs):
        line, chain = record(doc, chain)
        data += line
        chains.append(chain)
    path.write_bytes(data)
    n = len(docs) if acked is None else acked
    mark = Mark(mark_path(path))
    mark.write(n, chains[n])
    mark.close()


def resign(path, line, **change):
    """Change line ``line`` and sign the journal again: a misfit to replay, not damage."""
    docs = [{k: v for k, v in json.loads(t).items() if k not in ('crc', 'chain')}
            for t in path.read_text().splitlines()]
    docs[line - 1].update(change)
    header = {k: v for k, v in docs[0].items() if k not in ('format', 'version')}
    write_journal(path, docs[1:], header)


def identity_of(path):
    """Return a journal's identity as its header holds it (to open it the way the learner does)."""
    with open(path) as fh:
        head = json.loads(fh.readline())
    return {k: v for k, v in head.items() if k not in ('format', 'version', 'crc', 'chain')}
