"""Code style as ament's linters check it (what a ROS package template ships), in-process."""

from pathlib import Path

from ament_flake8.main import main_with_errors as flake8_main
from ament_pep257.main import main as pep257_main
import pytest

REPO = Path(__file__).resolve().parents[1]
CODE = [str(REPO / d) for d in ('biped_sim', 'biped_control', 'bench', 'docs', 'setup.py')]


@pytest.mark.linter
def test_flake8():
    rc, errors = flake8_main(argv=CODE + [str(REPO / 'test')])
    assert rc == 0, f'{len(errors)} flake8 errors:\n' + '\n'.join(errors)


@pytest.mark.linter
def test_pep257_google_style():
    # Package code: Google docstrings, every public function documented.
    assert pep257_main(argv=['--convention', 'google'] + CODE) == 0


@pytest.mark.linter
def test_pep257_tests():
    # Test names say what they check; their docstrings are optional.
    assert pep257_main(argv=['--convention', 'google', '--add-ignore', 'D103', 'D107', '--',
                             str(REPO / 'test')]) == 0
