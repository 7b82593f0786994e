"""A PyBullet client of its own, without the banner PyBullet prints on every connect."""

from contextlib import contextmanager
import os
import sys
from typing import Iterator

from pybullet_utils.bullet_client import BulletClient


@contextmanager
def _stdout_silenced() -> Iterator[None]:
    """Send the C library's stdout to /dev/null meanwhile (Python's own output is flushed)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, 'wb') as null:
            os.dup2(null.fileno(), 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def quiet_client(mode: int) -> BulletClient:
    """Return a new PyBullet client without the banner it prints on every connect.

    PyBullet's C code prints `argv[0]=` (and, with the GUI, its build info) to stdout on each
    connection: one line per trial in the main job's log.
    """
    with _stdout_silenced():
        return BulletClient(mode)
