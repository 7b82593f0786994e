"""The PyBullet plant and its pure parts: contacts, sole wrenches, initial state, deviations.

Importing this package imports PyBullet with its C library's stdout silenced: PyBullet prints
its build time on import, a line a user's log does not need.
"""

import importlib
import os
import sys


def _import_pybullet_quietly() -> None:
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.close(null)
        importlib.import_module('pybullet')
    finally:
        os.dup2(saved, 1)
        os.close(saved)


_import_pybullet_quietly()
