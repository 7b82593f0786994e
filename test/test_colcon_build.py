"""The package builds with colcon like on a Jazzy install, and lands where `ros2 run` looks."""

import os
from pathlib import Path
import shutil
import subprocess
import sys
import sysconfig

import pytest
import yaml

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[1]
PACKAGE = 'biped_garic'


def _executables():
    """Return the executable names declared in setup.py (its EXECUTABLES table)."""
    ns = {}
    text = (REPO / 'setup.py').read_text(encoding='utf-8')
    start = text.index('EXECUTABLES = {')
    exec(text[start:text.index('}', start) + 1], ns)  # noqa: S102 - our own literal table
    return list(ns['EXECUTABLES'])


@pytest.fixture(scope='module')
def install_space(tmp_path_factory):
    colcon = Path(sys.executable).with_name('colcon')
    if not colcon.exists():
        pytest.fail('colcon is not installed in the test environment (requirements.txt)')
    ws = tmp_path_factory.mktemp('ws')
    shutil.copytree(REPO, ws / 'src' / PACKAGE, ignore=shutil.ignore_patterns(
        '.git', '.venv', 'build', 'install', 'log', '__pycache__', '*.egg-info', 'report',
        '.pytest_cache', '.hypothesis'))
    proc = subprocess.run([str(colcon), 'build', '--base-paths', 'src'], cwd=ws,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return ws / 'install'


def test_every_executable_lands_in_lib_package(install_space):
    lib = install_space / PACKAGE / 'lib' / PACKAGE
    for name in _executables():
        assert (lib / name).is_file() and os.access(lib / name, os.X_OK), name


def test_package_xml_and_config_land_in_share(install_space):
    share = install_space / PACKAGE / 'share' / PACKAGE
    assert (share / 'package.xml').is_file()
    assert 'stepping' in yaml.safe_load(
        (share / 'config' / 'biped.yaml').read_text())['/**']['ros__parameters']
    marker = install_space / PACKAGE / 'share/ament_index/resource_index/packages' / PACKAGE
    assert marker.is_file()


def test_ament_index_resolves_the_package_and_the_executable_runs(install_space):
    prefix = install_space / PACKAGE
    site = prefix / Path(sysconfig.get_path('purelib')).relative_to(sys.prefix)
    env = dict(os.environ, AMENT_PREFIX_PATH=str(prefix), PYTHONPATH=str(site))
    probe = ('from ament_index_python.packages import get_package_prefix, '
             'get_package_share_directory as share;'
             f'print(get_package_prefix("{PACKAGE}")); print(share("{PACKAGE}"))')
    out = subprocess.run([sys.executable, '-c', probe], env=env, capture_output=True,
                         text=True, timeout=60, cwd='/')
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [str(prefix), str(prefix / 'share' / PACKAGE)]
    # What `ros2 run biped_garic biped_sim` executes: <prefix>/lib/<package>/<executable>.
    # A bad parameter makes it exit at once with a message, which proves it imports and runs.
    exe = prefix / 'lib' / PACKAGE / 'biped_sim'
    run = subprocess.run([str(exe), '--ros-args', '-p', 'friction:=-2.0'], env=env,
                         capture_output=True, text=True, timeout=60, cwd='/')
    assert run.returncode == 2, run.stderr
    assert "parameter 'friction'" in run.stderr
    # It ran from the install space, not from the source tree.
    check = subprocess.run([sys.executable, '-c', 'import biped_sim; print(biped_sim.__file__)'],
                           env=env, capture_output=True, text=True, timeout=60, cwd='/')
    assert check.stdout.strip().startswith(str(prefix)), check.stdout
