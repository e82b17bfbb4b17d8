"""The interface build step of ./run setup: the include rewrite, the cache, one-line failures."""

import importlib.util
from pathlib import Path
import sys
import sysconfig

import numpy
import pytest

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location('build_interfaces',
                                              ROOT / 'scripts' / 'build_interfaces.py')
bi = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bi)

WHEEL_TEXT = ('INTERFACE_INCLUDE_DIRECTORIES "/opt/python/cp311-cp311/include/python3.11;'
              '/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"\n')


def test_exported_include_folders_are_rewritten_once(tmp_path):
    f = tmp_path / 'share' / 'std_msgs' / 'cmake' / 'export_std_msgs__pyExport.cmake'
    f.parent.mkdir(parents=True)
    f.write_text(WHEEL_TEXT)
    right = tmp_path / 'share' / 'nav_msgs' / 'cmake' / 'ok.cmake'
    right.parent.mkdir(parents=True)
    right.write_text('INTERFACE_INCLUDE_DIRECTORIES "/usr/include"\n')
    assert bi.fix_exported_includes(tmp_path) == 1
    text = f.read_text()
    assert '/opt/python' not in text
    assert sysconfig.get_paths()['include'] in text and numpy.get_include() in text
    assert bi.fix_exported_includes(tmp_path) == 0          # idempotent
    assert f.read_text() == text and right.read_text().endswith('"/usr/include"\n')


def test_a_missing_tool_is_one_line(tmp_path, monkeypatch):
    monkeypatch.setattr(bi.shutil, 'which', lambda name: None)
    with pytest.raises(bi.BuildError) as exc:
        bi.build(tmp_path, force=True)
    msg = str(exc.value)
    assert '\n' not in msg
    assert msg == 'missing cmake and a C++ compiler (g++) (apt-get install cmake g++)'


def test_a_failed_step_names_the_problem_and_the_log():
    log = "CMake Warning: x\nModuleNotFoundError: No module named 'catkin_pkg'\nmore\n"
    assert bi._first_problem(log) == "ModuleNotFoundError: No module named 'catkin_pkg'"
    assert bi._first_problem('') == 'no output'


def test_hash_changes_with_the_sources(tmp_path, monkeypatch):
    src = tmp_path / 'pkg'
    (src / 'msg').mkdir(parents=True)
    (src / 'msg' / 'A.msg').write_text('int32 a\n')
    monkeypatch.setattr(bi, 'ROOT', Path('/'))
    h1 = bi.source_hash(src)
    assert bi.source_hash(src) == h1
    (src / 'msg' / 'A.msg').write_text('int32 b\n')
    assert bi.source_hash(src) != h1


def test_a_second_setup_does_not_rebuild(tmp_path, monkeypatch):
    def no_command(*args, **kwargs):
        raise AssertionError('a cached build ran a command')

    monkeypatch.setattr(bi, '_run', no_command)
    (tmp_path / '.interfaces_installed').write_text(bi.source_hash() + '\n')
    monkeypatch.setattr(bi, 'importable', lambda *args: True)
    assert bi.build(tmp_path) == 'pref_learning_interfaces: up to date'
    monkeypatch.setattr(bi, 'importable', lambda *args: False)   # stamp but no package
    with pytest.raises(AssertionError, match='a cached build ran a command'):
        bi.build(tmp_path)


def test_this_venv_holds_the_built_interfaces():
    stamp = Path(sys.prefix) / '.interfaces_installed'
    if not stamp.is_file() or stamp.read_text().strip() != bi.source_hash():
        pytest.skip('this venv holds no build of these interface sources: ./run setup builds it')
    assert bi.importable(Path(sys.prefix))
