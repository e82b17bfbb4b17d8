"""
The ``pref-learning`` command line (also ``python -m pref_learning_ros``).

Subcommands: ``simulate`` (the paper's protocol, JSON out), ``compare`` (two result files,
per iteration, with a Mann-Whitney test), ``reproduce`` (the paper's experiments and a report),
``plan WEIGHTS`` (an optimal path for given weights), ``bank build SCENARIO...`` (cache a
scenario's bank), ``scenarios`` (bundled scenario names), ``check FILE`` (validate a scenario),
``render`` (a PNG of a query pair or a learned path).
Exit codes (``EXIT_*`` below, also in ``--help`` and ``docs/cli.md``): 0 success, 1 an
unexpected failure, 2 a usage error, 3 an unreadable or invalid input.
"""

from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

from pref_learning_ros.cli_commands import (cmd_bank_build, cmd_check, cmd_compare, cmd_plan,
                                            cmd_reproduce, cmd_scenarios, cmd_simulate,
                                            InputError)
from pref_learning_ros.core.bank import REGRET_FORMS
from pref_learning_ros.core.methods import ALL_METHODS, DEFAULT_METHOD
from pref_learning_ros.core.users import USER_MODELS
from pref_learning_ros.display.render_cli import add_parser as add_render_parser
from pref_learning_ros.errors import ScenarioError
from pref_learning_ros.experiments.simulation import METRICS

EXIT_OK = 0            # the command did its job
EXIT_FAILURE = 1       # an unexpected failure (a bug): Python prints the traceback
EXIT_USAGE = 2         # a usage error: argparse's own code (unknown option, bad value, ...)
EXIT_INPUT = 3         # an unreadable or invalid input (scenario, result file, weights, ...)
DEFAULT_JOBS = 1       # worker processes of every --jobs option; 0 means all cores
SCHEDULER_HELP = ("run on Dask: 'local' (a LocalCluster of --jobs workers) or a scheduler "
                  'address such as tcp://host:8786 (default: local processes)')

EXIT_EPILOG = f"""\
exit codes:
  {EXIT_OK}  success
  {EXIT_FAILURE}  an unexpected failure (a bug; the traceback is printed)
  {EXIT_USAGE}  a usage error: unknown option, missing argument, value out of range
  {EXIT_INPUT}  an unreadable or invalid input: unknown or malformed scenario, unreadable
     result file, bad weights, a start-goal pair that does not exist, an output folder
     that does not exist or cannot be written, an empty or unreachable --scheduler address
"""
JOBS_EPILOG = f"""
--jobs N (simulate, reproduce, bank build): worker processes, default {DEFAULT_JOBS}; 0 means
all cores. Results never depend on it.
"""
EPILOG = EXIT_EPILOG + JOBS_EPILOG     # the top-level --help: every subcommand


def shows_default(action: argparse.Action) -> bool:
    """Say whether an option has a default worth printing (not unset, not a flag's False)."""
    default = action.default
    return bool(action.option_strings) and not (
        default is None or default is False or default is argparse.SUPPRESS or default == [])


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keep the epilog's layout and show every option's default (``--help`` is the reference)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ''
        if '%(default)' not in text and shows_default(action):
            text += ' (default: %(default)s)'
        return text


def subparser_options(jobs: bool) -> dict:
    """Return the ``add_parser`` keywords of a subcommand: the formatter and its epilog."""
    return {'epilog': EXIT_EPILOG + (JOBS_EPILOG if jobs else ''),
            'formatter_class': HelpFormatter}


def _add_simulate(sub) -> None:
    sp = sub.add_parser('simulate', help="run the paper's simulated-user protocol",
                        **subparser_options(jobs=True))
    sp.add_argument('--scenario', default='mobile-s', help='bundled name or scenario file')
    sp.add_argument('--method', choices=ALL_METHODS, default=DEFAULT_METHOD,
                    help="learner and query selector: 'lookahead' (default) is the project's, "
                    "'regret' the paper's")
    sp.add_argument('--runs', type=int, default=200, help='simulated users, one run each')
    sp.add_argument('--iterations', type=int, default=10, help='questions per run')
    sp.add_argument('--seed', type=int, default=0, help='base seed of every random stream')
    sp.add_argument('--out', help='write the JSON result here')
    sp.add_argument('--bank-size', type=int, help="|Omega| (default: the scenario's)")
    sp.add_argument('--p', type=float, help="the learner's p (default: the scenario's)")
    sp.add_argument('--form', choices=REGRET_FORMS, default=REGRET_FORMS[0],
                    help='regret form: excess or the paper-literal ratio')
    sp.add_argument('--user-model', choices=USER_MODELS, default=USER_MODELS[0],
                    help="the simulated users' choice model")
    sp.add_argument('--temperature', type=float, default=1.0,
                    help="the simulated users' noise T (logistic: P(A) = sigmoid(du / T))")
    sp.add_argument('--start-goal', type=int, help='use one start-goal pair for every run')
    _add_jobs(sp)
    sp.add_argument('--scheduler', metavar='ADDRESS', help=SCHEDULER_HELP)
    sp.add_argument('--quiet', action='store_true', help='no progress bar')
    sp.set_defaults(func=cmd_simulate, parser=sp)


def _add_jobs(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--jobs', type=int, default=DEFAULT_JOBS,
                        help='worker processes (0: all cores)')


def _add_plan(sub) -> None:
    pp = sub.add_parser('plan', help='print the optimal path for given weights',
                        **subparser_options(jobs=False))
    pp.add_argument('weights', nargs='*', metavar='WEIGHTS',
                    help="one per feature, comma- or space-separated ('0.1,0.2,1' or "
                         "'0.1 0.2 1'); put '--' first if the first one is negative")
    pp.add_argument('--weights', dest='weights_opt', metavar='W1,W2,...',
                    help='the old spelling of WEIGHTS, still accepted')
    pp.add_argument('--scenario', default='mobile-s', help='bundled name or scenario file')
    pp.add_argument('--start-goal', type=int, default=0, help='start-goal pair')
    pp.set_defaults(func=cmd_plan, parser=pp)


def _add_compare(sub) -> None:
    mp = sub.add_parser('compare', help='compare two simulate result files per iteration',
                        **subparser_options(jobs=False))
    mp.add_argument('first', metavar='FIRST', help='a simulate --out file')
    mp.add_argument('second', metavar='SECOND', help='another one')
    mp.add_argument('--metric', default=METRICS[0], choices=METRICS,
                    help='the per-run figure compared')
    mp.set_defaults(func=cmd_compare, parser=mp)


def _add_reproduce(sub) -> None:
    rp = sub.add_parser('reproduce', help="run the paper's experiments and write a report",
                        **subparser_options(jobs=True))
    rp.add_argument('--out', default='reports/reproduction', help='output folder')
    rp.add_argument('--quick', action='store_true', help='a small version (CI)')
    _add_jobs(rp)
    rp.add_argument('--env', action='append', help='environment (repeatable; default all)')
    rp.add_argument('--ablations', action='store_true',
                    help='also run sample-regret, regret-literal and random on the same users, '
                    'into ablations.json and ablations.md')
    rp.add_argument('--scheduler', metavar='ADDRESS', help=SCHEDULER_HELP)
    rp.add_argument('--study', default='reports/learners/results.json', metavar='FILE',
                    help="with --ablations: the learner study's results.json whose tables "
                    'ablations.md adds (default: %(default)s)')
    rp.add_argument('--quiet', action='store_true', help='no progress bars')
    rp.add_argument('--dry-run', action='store_true',
                    help='list the chunks to compute and the estimated time per experiment; '
                    'compute nothing')
    rp.set_defaults(func=cmd_reproduce, parser=rp)


def _add_bank(sub) -> None:
    bp = sub.add_parser('bank', help='build the cached pools and banks of a scenario')
    bsub = bp.add_subparsers(dest='bank_command', required=True)
    b = bsub.add_parser('build', help='build (or verify and load) the cached bank',
                        **subparser_options(jobs=True))
    b.add_argument('scenarios', nargs='*', metavar='SCENARIO',
                   help='bundled names or scenario files')
    b.add_argument('--scenario', dest='scenario_opt', action='append', default=[],
                   metavar='SCENARIO', help='the old spelling, still accepted (repeatable)')
    _add_jobs(b)
    b.add_argument('--rebuild', action='store_true', help='rebuild even if a valid file exists')
    b.add_argument('--quiet', action='store_true', help='no progress bar')
    b.set_defaults(func=cmd_bank_build, parser=b)


def _add_check(sub) -> None:
    cp = sub.add_parser('check', help='validate a scenario and count its distinct paths',
                        **subparser_options(jobs=False))
    cp.add_argument('scenario', nargs='?', metavar='FILE',
                    help='a scenario file (or a bundled name)')
    cp.add_argument('--scenario', dest='scenario_opt', metavar='FILE',
                    help='the old spelling of FILE, still accepted')
    cp.set_defaults(func=cmd_check, parser=cp)


def build_parser() -> argparse.ArgumentParser:
    """Make the ``pref-learning`` parser with every subcommand."""
    ap = argparse.ArgumentParser(prog='pref-learning', description=__doc__.splitlines()[1],
                                 epilog=EPILOG,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest='command', required=True)
    _add_simulate(sub)
    _add_plan(sub)
    _add_compare(sub)
    _add_reproduce(sub)
    sub.add_parser('scenarios', help='list bundled scenarios',
                   **subparser_options(jobs=False)).set_defaults(func=cmd_scenarios)
    _add_bank(sub)
    _add_check(sub)
    add_render_parser(sub, **subparser_options(jobs=False))    # render: PNGs of queries
    return ap


def _one_of(ap: argparse.ArgumentParser, new, old, what: str):
    """Take an input given either positionally (``new``) or by its old option (``old``)."""
    if new and old:
        ap.error(f'give {what} once, not both positionally and as an option')
    if not (new or old):
        ap.error(f'{what} is required')
    return new or old


def check_args(ap: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Range checks argparse cannot do, and the old spellings; errors exit 2 (usage)."""
    ap = getattr(args, 'parser', ap)           # the subcommand's parser: its usage line
    if getattr(args, 'jobs', 0) < 0:
        ap.error('--jobs must be >= 0 (0: all cores)')
    if args.command == 'simulate':
        for name in ('runs', 'iterations'):
            if getattr(args, name) < 1:
                ap.error(f'--{name} must be >= 1')
        if args.bank_size is not None and args.bank_size < 2:
            ap.error('--bank-size must be >= 2')
        if args.p is not None and not 0.5 < args.p <= 1.0:
            ap.error('--p must be in (0.5, 1]')
        if not args.temperature > 0:
            ap.error('--temperature must be > 0')
    elif args.command == 'plan':
        args.weights = _one_of(ap, ' '.join(args.weights), args.weights_opt, 'WEIGHTS')
    elif args.command == 'check':
        args.scenario = _one_of(ap, args.scenario, args.scenario_opt, 'FILE')
    elif args.command == 'bank':
        args.scenarios = args.scenarios + args.scenario_opt
        if not args.scenarios:
            ap.error('give at least one SCENARIO')


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run one subcommand and return its exit code (see ``EXIT_*``)."""
    ap = build_parser()
    args = ap.parse_args(argv)
    check_args(ap, args)
    try:
        return args.func(args)
    except (ScenarioError, InputError) as exc:
        print(f'pref-learning: error: {exc}', file=sys.stderr)
        return EXIT_INPUT


if __name__ == '__main__':
    sys.exit(main())
