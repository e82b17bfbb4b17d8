"""The README as a front door: its example is the package doctest, its tour and links are real."""

import doctest
import pathlib
import re

import pref_learning_ros

ROOT = pathlib.Path(__file__).resolve().parent.parent
README = (ROOT / 'README.md').read_text()


def example_lines(text: str) -> list[str]:
    """Return the first doctest block of ``text``: from the first ``>>>`` to a blank line."""
    lines = [line.strip() for line in text.splitlines()]
    start = next(i for i, line in enumerate(lines) if line.startswith('>>>'))
    end = next((i for i in range(start, len(lines)) if not lines[i] or lines[i] == '```'),
               len(lines))
    return lines[start:end]


def readme_example() -> str:
    match = re.search(r'```pycon\n(.*?)```', README, re.S)
    assert match, 'the README has no ```pycon example block'
    return match.group(1)


def test_the_readme_example_is_the_package_docstring_example():
    block = example_lines(readme_example())
    assert len(block) >= 8
    assert block == example_lines(pref_learning_ros.__doc__)


def test_the_readme_example_runs():
    test = doctest.DocTestParser().get_doctest(readme_example(), {}, 'README', 'README.md', 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.attempted >= 8 and result.failed == 0


def tour_rows() -> list[str]:
    section = README.split('## A short tour', 1)[1].split('\n## ', 1)[0]
    return [line for line in section.splitlines() if line.startswith('| `')]


def test_every_path_in_the_tour_exists():
    for row in tour_rows():
        first = row.split('|')[1]
        names = re.findall(r'`([^`]+)`', first)
        folder = None
        for name in names:
            path = ROOT / name if '/' in name else (folder or ROOT) / name
            assert path.exists(), f'README tour names {name}, which does not exist'
            folder = path.parent if path.is_file() else folder


def test_the_tour_covers_every_subpackage_and_top_level_module():
    text = '\n'.join(tour_rows())
    pkg = ROOT / 'pref_learning_ros'
    for sub in sorted(p for p in pkg.iterdir() if (p / '__init__.py').is_file()):
        assert f'pref_learning_ros/{sub.name}/' in text, sub.name
    for sub in sorted((pkg / 'environments').iterdir()):
        if (sub / '__init__.py').is_file():
            assert f'`{sub.name}/`' in text, sub.name
    for mod in sorted(pkg.glob('*.py')):
        if mod.name not in ('__init__.py', '__main__.py'):
            assert f'{mod.name}`' in text, mod.name


def test_every_local_link_of_the_readme_and_docs_exists():
    pages = [ROOT / 'README.md', *sorted((ROOT / 'docs').glob('*.md'))]
    for page in pages:
        for target in re.findall(r'\]\(([^)#\s]+)(?:#[^)]*)?\)', page.read_text()):
            if not target.startswith(('http://', 'https://')):
                assert (page.parent / target).exists(), f'{page.name} links to {target}'


def section(title: str) -> str:
    """Return the README section under ``## title`` (up to the next ``## ``)."""
    assert f'\n## {title}\n' in README, f'the README has no "## {title}" section'
    return README.split(f'\n## {title}\n', 1)[1].split('\n## ', 1)[0]


def test_the_readme_is_a_front_door_of_about_120_lines():
    assert len(README.splitlines()) <= 145, 'the README grew past a front door: move it to docs/'
    for title in ('Quick start', 'Answer as an operator', 'Use it on your own robot',
                  'On your map (Nav2)', 'A short tour', 'Results', 'Documentation'):
        assert section(title).strip(), title
    assert '![' in README.split('\n## ', 1)[0], 'a picture before the first section'
    links = set(re.findall(r'\]\((docs/[^)#\s]+)', README))
    for page in ('nodes', 'cli', 'scenarios', 'results', 'learners', 'deviations',
                 'threat-model', 'console', 'map', 'reliability'):
        assert f'docs/{page}.md' in links, f'the README does not link docs/{page}.md'
    assert not re.search(r'^\|.*\|.*\|.*\|', README.split('## Results', 1)[1], re.M), \
        'results tables belong in docs/results.md and docs/learners.md'


def test_the_two_commands_are_the_run_script_s_and_ci_calls_the_test_one():
    quick = section('Quick start')
    assert re.search(r'```bash\n\./run demo\n\./run test\n```', quick)
    run = (ROOT / 'run').read_text()
    assert re.search(r'^\s+demo\)', run, re.M) and re.search(r'^\s+test\)', run, re.M)
    ci = (ROOT / '.ci' / 'run').read_text()
    assert re.search(r'^\./run test$', ci, re.M), '.ci/run must call the README test command'


def console_scripts() -> set[str]:
    setup = (ROOT / 'setup.py').read_text()
    return set(re.findall(r"'([\w-]+) = pref_learning_ros[\w.]*:main'", setup))


def test_the_readme_commands_run_with_the_system_python():
    """``python -m`` needs the venv's Python: every command is ``./run`` or ``.venv/bin/``."""
    code = '\n'.join(re.findall(r'`([^`\n]+)`', README) + re.findall(r'```bash\n(.*?)```',
                                                                     README, re.S))
    bare = [m.group(0) for m in re.finditer(r'(?<![/\w])python3? -m \S+', code)]
    assert not bare, f'the README gives {bare}: write .venv/bin/python -m ... or ./run'
    scripts = console_scripts()
    assert {'planner_node', 'learner_node', 'console_node'} <= scripts
    for name in re.findall(r'\.venv/bin/([\w-]+)', README):
        assert name in scripts | {'python'}, f'.venv/bin/{name} is not installed by setup.py'
    for path in re.findall(r'((?:config|scripts)/[\w/.-]+\.(?:yaml|py))', README):
        assert (ROOT / path).is_file(), path


def test_the_operator_section_starts_everything_the_console_needs():
    text = section('Answer as an operator')
    for node in ('planner_node', 'learner_node', 'console_node'):
        assert re.search(rf'\.venv/bin/{node} --ros-args --params-file config/\w+\.yaml', text), \
            node
    assert 'ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST' in text and 'ROS_DOMAIN_ID=' in text


def test_the_readme_names_the_default_learner():
    from pref_learning_ros.core.methods import DEFAULT_METHOD
    named = re.findall(r'[Dd]efault learner \(`([\w-]+)`\)', README)
    assert named and set(named) == {DEFAULT_METHOD}


WORKSHOP_WORDS = re.compile(r"\bissue \d+|\bissues? \d+ items?|\bthis branch\b|\bthe issue's\b",
                            re.I)


def user_facing_texts():
    """Yield ``(name, text)`` of every page, parameter file and help text a user reads."""
    from pref_learning_ros.cli import build_parser
    for page in [ROOT / 'README.md', *sorted((ROOT / 'docs').glob('*.md')),
                 *sorted((ROOT / 'config').glob('*.yaml'))]:
        yield page.relative_to(ROOT).as_posix(), page.read_text()
    parser = build_parser()
    yield 'pref-learning --help', parser.format_help()
    for action in parser._subparsers._group_actions:
        for name, sub in action.choices.items():
            yield f'pref-learning {name} --help', sub.format_help()


def test_no_words_of_the_workshop_in_user_facing_text():
    for name, text in user_facing_texts():
        found = WORKSHOP_WORDS.findall(text)
        assert not found, f'{name} says {found}: say what it means for the user instead'
