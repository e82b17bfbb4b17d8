"""The answer grammar of ``query/answer``: ``A``, ``B``, ``<id>:A`` or ``<id> A``."""

from __future__ import annotations

import re
from typing import Optional

ANSWER_GRAMMAR = ("'A' or 'B' (answers the current query), or '<id>:A' / '<id> A' "
                  '(answers query <id> only); case and spaces do not matter')

_ANSWER = re.compile(r'^\s*(?:(\d+)\s*(?::|\s)\s*)?([ab])\s*$', re.IGNORECASE)


def parse_answer(text: str) -> tuple[Optional[int], int]:
    """
    ``(query_id or None, choice)`` with choice 0 for A and 1 for B.

    Raises ``ValueError`` quoting the text and the grammar when it is not an answer.
    """
    if not isinstance(text, str):
        raise ValueError(f'an answer must be text, got {type(text).__name__}')
    m = _ANSWER.match(text)
    if m is None:
        shown = text if len(text) <= 40 else text[:37] + '...'
        raise ValueError(f'cannot read answer {shown!r}: expected {ANSWER_GRAMMAR}')
    qid = int(m.group(1)) if m.group(1) is not None else None
    return qid, 0 if m.group(2).upper() == 'A' else 1
