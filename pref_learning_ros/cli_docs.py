"""
The table of every ``pref-learning`` option in ``docs/cli.md``, made from the parser itself.

``python -m pref_learning_ros.cli_docs`` rewrites the table between its two markers in
``docs/cli.md``; ``test/test_docs.py`` fails when the file's table is not the parser's, so an
option, a default or a help text cannot change without the doc.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
from typing import Iterator

from pref_learning_ros.cli import build_parser, shows_default

BEGIN = ('<!-- the options table: made by `.venv/bin/python -m pref_learning_ros.cli_docs` '
         'from the parser; do not edit -->')
END = '<!-- end of the options table -->'
CLI_DOC = pathlib.Path(__file__).resolve().parent.parent / 'docs' / 'cli.md'


def subcommands(parser: argparse.ArgumentParser, prefix: str = ''
                ) -> Iterator[tuple[str, argparse.ArgumentParser]]:
    """Yield ``(name, parser)`` of every leaf subcommand (``bank build`` too)."""
    groups = parser._subparsers._group_actions if parser._subparsers else []
    for action in groups:
        for name, sub in action.choices.items():
            if sub._subparsers is not None:
                yield from subcommands(sub, f'{prefix}{name} ')
            else:
                yield f'{prefix}{name}', sub


def _cell(text: str) -> str:
    return ' '.join(str(text).split()).replace('|', '\\|')


def cli_options_table() -> str:
    """Return the Markdown table of every option: command, option, default, meaning."""
    rows = ['| command | option | default | meaning |', '| --- | --- | --- | --- |']
    for name, sub in subcommands(build_parser()):
        for action in sub._actions:
            if not action.option_strings or action.dest == 'help':
                continue
            opt = ', '.join(action.option_strings)
            if action.choices:
                opt += ' {' + ','.join(map(str, action.choices)) + '}'
            elif action.nargs != 0:
                opt += f' {action.metavar or action.dest.upper()}'
            default = action.default
            shown = f'`{default}`' if shows_default(action) else ''
            meaning = (action.help or '') % {'default': default}
            rows.append(f'| `{name}` | `{_cell(opt)}` | {shown} | {_cell(meaning)} |')
    return '\n'.join([BEGIN, *rows, END])


def main() -> int:
    """Write the table into ``docs/cli.md`` between its markers."""
    text = CLI_DOC.read_text()
    if BEGIN not in text or END not in text:
        print(f'{CLI_DOC}: no options table markers', file=sys.stderr)
        return 3
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    CLI_DOC.write_text(head + cli_options_table() + tail)
    print(f'wrote the options table of {CLI_DOC}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
