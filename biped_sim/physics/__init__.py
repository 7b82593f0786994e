"""The PyBullet plant and its pure parts: contacts, sole wrenches, initial state, deviations.

Importing this package imports PyBullet with its C library's stdout silenced: PyBullet prints
its build time on import, a line a user's log does not need.
"""

import ctypes
import importlib
import os
import sys


def _import_pybullet_quietly() -> None:
    # PyBullet's C code writes the banner through C stdio, to stdout or stderr depending on the
    # build, and buffers it when the stream is a file or a pipe: both descriptors point to
    # /dev/null during the import, and C's buffers are flushed before they are restored.
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        for fd in saved:
            os.dup2(null, fd)
        os.close(null)
        importlib.import_module('pybullet')
        try:
            ctypes.CDLL(None).fflush(None)
        except (OSError, AttributeError):     # no C library to flush: nothing was buffered
            pass
    finally:
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)


_import_pybullet_quietly()
