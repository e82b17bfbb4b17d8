"""The core imports and runs with only numpy and scipy: no rclpy, no messages, no YAML."""

import subprocess
import sys
import textwrap


def test_core_runs_without_ros_or_yaml():
    code = textwrap.dedent("""
        import importlib.abc, sys
        BLOCKED = ('rclpy', 'std_msgs', 'nav_msgs', 'geometry_msgs', 'yaml', 'tqdm',
                   'msg_adapters')
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split('.')[0] in BLOCKED:
                    raise ImportError('blocked: ' + name)
        sys.meta_path.insert(0, Block())
        import json
        from pref_learning_ros import bank, experiment, lattice, learning, metrics, model
        from pref_learning_ros import scenario, users
        data = json.load(open(sys.argv[1]))
        scen = scenario.scenario_from_dict(data)
        cfg = experiment.SimulationConfig(runs=2, iterations=3)
        res = experiment.simulate(scen, cfg)
        assert len(res['runs']) == 2
        print('core ok')
    """)
    import json
    import tempfile
    import yaml
    from pref_learning_ros.scenario import scenario_dirs
    src = next(d / 'mobile-s.yaml' for d in scenario_dirs() if (d / 'mobile-s.yaml').exists())
    with tempfile.NamedTemporaryFile('w', suffix='.json', delete=False) as fh:
        json.dump(yaml.safe_load(src.read_text()), fh)
    proc = subprocess.run([sys.executable, '-c', code, fh.name], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert 'core ok' in proc.stdout


def test_core_modules_never_import_ros():
    import pathlib
    import re
    root = pathlib.Path(__file__).resolve().parent.parent / 'pref_learning_ros'
    offenders = []
    for f in root.glob('*.py'):
        text = f.read_text()
        if re.search(r'^\s*(import|from)\s+(rclpy|\w+_msgs|msg_adapters)\b', text, re.M):
            offenders.append(f.name)
    assert offenders == []
