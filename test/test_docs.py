"""The docs say what the code does: the answer grammar, the CLI's options, defaults and codes."""

import pathlib
import re

from msg_adapters.answers import parse_answer, WORDS
from pref_learning_ros.cli import build_parser, shows_default

ROOT = pathlib.Path(__file__).resolve().parent.parent
DOCS = ROOT / 'docs'


def doc_section(page: str, title: str) -> str:
    text = (DOCS / page).read_text()
    assert f'\n## {title}\n' in text, f'docs/{page} has no "## {title}"'
    return text.split(f'\n## {title}\n', 1)[1].split('\n## ', 1)[0]


def test_the_answer_grammar_in_the_docs_is_the_parser_s():
    """Every word the parser takes is documented, and every documented example parses."""
    text = doc_section('nodes.md', 'Answer grammar')
    table = {w for row in re.findall(r'^\| (.+?) \|', text, re.M) for w in
             re.findall(r'`([^`]+)`', row)}
    assert {w.upper() if len(w) == 1 and w.isalpha() else w for w in WORDS} == table, \
        'the words of the table are not those of msg_adapters/answers.py WORDS'
    quoted = re.findall(r'`([^`\n]+)`', text.split('```', 1)[0])
    examples = [q for q in quoted if q != '<id>' and not re.search(r'[/_.]', q)]
    examples += re.findall(r'"\{data: ([^}]+)\}"', text)
    assert len(examples) >= 8
    for example in examples:
        parse_answer(example.replace('<id>', '4'))          # raises on a wrong example
    for word in ('same', 'undo'):
        answer = parse_answer(f'4 {word}')
        assert answer.query_id == 4 and answer.word == word


def subcommands():
    """Yield ``(name, parser)`` of every ``pref-learning`` subcommand (``bank build`` too)."""
    parser = build_parser()
    for action in parser._subparsers._group_actions:
        for name, sub in action.choices.items():
            if sub._subparsers is not None:
                for inner in sub._subparsers._group_actions:
                    for name2, sub2 in inner.choices.items():
                        yield f'{name} {name2}', sub2
            else:
                yield name, sub


def options(sub):
    for action in sub._actions:
        if action.option_strings and action.dest != 'help':
            yield action


def test_every_subcommand_is_in_the_cli_doc():
    text = (DOCS / 'cli.md').read_text()
    for name, _ in subcommands():
        assert re.search(rf'^\| `{name}\b', text, re.M), f'docs/cli.md has no row for {name}'


def test_every_option_and_default_in_help_is_the_cli_doc_s():
    """``--help`` shows each option's default; docs/cli.md's table of options is the parser's."""
    from pref_learning_ros.cli_docs import cli_options_table
    text = (DOCS / 'cli.md').read_text()
    assert cli_options_table() in text, (
        "docs/cli.md: the table of options is not the parser's; run "
        '.venv/bin/python -m pref_learning_ros.cli_docs')
    for name, sub in subcommands():
        help_text = sub.format_help()
        for action in options(sub):
            if shows_default(action):
                assert f'(default: {action.default})' in ' '.join(help_text.split()), \
                    f'pref-learning {name} --help does not show the default of ' \
                    f'{action.option_strings[0]}'


def test_the_jobs_note_is_only_on_subcommands_with_jobs():
    for name, sub in subcommands():
        has_jobs = any('--jobs' in a.option_strings for a in options(sub))
        says_jobs = '--jobs N' in (sub.epilog or '')
        assert has_jobs == says_jobs, name


def test_the_node_docs_give_commands_that_run_with_the_system_python():
    """``python -m`` fails with the system Python: the docs give ``.venv/bin/…`` or ``./run``."""
    for page in ('nodes.md', 'console.md', 'reliability.md', 'map.md'):
        text = (DOCS / page).read_text()
        bare = re.findall(r'(?<![/\w])python3? -m pref_learning_ros\S*', text)
        assert not bare, f'docs/{page} gives {bare}: write .venv/bin/<node> or ./run'


def test_the_documented_exit_codes_of_render_and_the_demo_are_the_code_s():
    from pref_learning_ros.cli import EXIT_INPUT
    from pref_learning_ros.nodes import demo
    render = (DOCS / 'console.md').read_text().split('`pref-learning render`', 1)[1]
    assert re.findall(r'exit code (\d)', render) == [str(EXIT_INPUT)]
    text = doc_section('nodes.md', 'The demo')
    for words in (f'exits {demo.EXIT_OK} only when', f'{demo.EXIT_FAILED} when a node ended',
                  f'{demo.EXIT_USAGE} for a\n  usage error', f'{demo.EXIT_INPUT} for an unknown'):
        assert words in text, f'docs/nodes.md, the demo: {words!r}'


def pictures_script():
    """Import ``scripts/console_screenshots.py``, the one maker of ``docs/images/``."""
    import importlib.util
    spec = importlib.util.spec_from_file_location('console_screenshots',
                                                  ROOT / 'scripts' / 'console_screenshots.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_pictures_show_what_their_captions_say_today():
    """Query 3 of the session is what the pictures of query 3 draw, with today's learner."""
    import json
    from pref_learning_ros.core.methods import DEFAULT_METHOD
    manifest = json.loads((DOCS / 'images' / 'pictures.json').read_text())
    pages = [ROOT / 'README.md', *DOCS.glob('*.md')]
    used = {m for page in pages for m in re.findall(r'images/([\w.-]+\.png)\)', page.read_text())}
    assert used <= set(manifest), f'pictures the script does not make: {used - set(manifest)}'
    assert all((DOCS / 'images' / name).is_file() for name in manifest)
    script = pictures_script()
    redo = '; run .venv/bin/python scripts/console_screenshots.py'
    for name, entry in manifest.items():
        assert entry['method'] == DEFAULT_METHOD, f'{name} shows another learner{redo}'
        if entry['scenario'] == 'mobile-s':              # cheap to recompute (Driver: a bank)
            what = 'learned' if 'learned' in entry else 'query'
            now = script.drawn('mobile-s', entry['run'], what, entry[what])
            assert now['drawn'] == entry['drawn'], f'{name} no longer draws {what} ' \
                f"{entry[what]} of run {entry['run']}{redo}"


COMMAND = re.compile(r'`(?:\.venv/bin/)?(?:python (?:-m )?\S+|pref-learning \w+|\./run \w+|'
                     r'scripts/\w+\.py)')


def test_no_figure_in_the_docs_without_the_command_that_made_it():
    for page in [ROOT / 'README.md', *sorted(DOCS.glob('*.md'))]:
        lines = page.read_text().splitlines()
        for k, line in enumerate(lines):
            if '![' not in line:
                continue
            end = k                                       # a caption may follow a group
            while end + 1 < len(lines) and ('![' in lines[end + 1] or not lines[end + 1]):
                end += 1
            near = '\n'.join(lines[max(0, k - 12):end + 4])
            assert COMMAND.search(near), \
                f'{page.name}:{k + 1}: a figure without the command that made it nearby'


def test_the_answer_queue_depth_in_the_docs_is_the_learner_s():
    from pref_learning_ros.nodes.learner_params import ANSWERS
    row = next(line for line in (DOCS / 'nodes.md').read_text().splitlines()
               if line.startswith('| `query/answer` |'))
    assert f'subscription keeps {ANSWERS.depth}' in row
