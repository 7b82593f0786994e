"""Save and load GARIC's learned parameters: an .npz of plain float arrays, no pickle.

Layout (format 1): ``format`` (int array, 1), ``aen_a`` (H, n+1), ``aen_b`` (n+1,), ``aen_c``
(H,), and for each action axis k ``asn{k}_labels`` (L_k, 3) antecedent labels (centre, left and
right spread; open sides stored as 1e9) and ``asn{k}_outputs`` (M_k, 3) consequent labels.
Files are written to a temporary name and renamed, so a crash never leaves half a file (and a
save removes the temporaries a killed writer left). A missing, corrupt (not a zip, arrays that
are not numbers, an empty or other format) or mismatched file raises `WeightsError`: the
learner is never silently reset.
"""

import os
from pathlib import Path
import tempfile
import zipfile

from biped_control.garic.learner import Garic
import numpy as np

FORMAT = 1


class WeightsError(RuntimeError):
    """A weights file that cannot be used (the message says which and why)."""


def _arrays(agent: Garic) -> dict:
    out = {'format': np.array([FORMAT]), 'aen_a': agent.aen.a, 'aen_b': agent.aen.b,
           'aen_c': agent.aen.c}
    for k, asn in enumerate(agent.asns):
        out[f'asn{k}_labels'] = asn.labels
        out[f'asn{k}_outputs'] = asn.out_labels
    return out


def save(agent: Garic, path: Path) -> None:
    """Write the agent's parameters to `path` atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    for orphan in path.parent.glob(f'{path.name}*.tmp'):
        # Left by a writer that was killed between writing and renaming.
        orphan.unlink(missing_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name, suffix='.tmp', dir=path.parent)
    try:
        with os.fdopen(fd, 'wb') as f:
            np.savez(f, **_arrays(agent))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load(agent: Garic, path: Path) -> None:
    """Replace the agent's parameters by those in `path`.

    Raises:
        WeightsError: if the file is missing, unreadable, of another format, holds non-finite
            values, or its shapes do not match the agent's rule bases and critic.
    """
    path = Path(path)
    if not path.is_file():
        raise WeightsError(f'no GARIC weights file at {path}')
    want = _arrays(agent)
    if not zipfile.is_zipfile(path):
        # np.load would guess 'pickled data' for any bytes that are not an .npz.
        raise WeightsError(f'corrupt GARIC weights file {path}: not an .npz (zip) archive')
    try:
        with np.load(path, allow_pickle=False) as f:
            got = {k: f[k] for k in f.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        raise WeightsError(f'corrupt GARIC weights file {path}: {e}') from e
    missing = sorted(set(want) - set(got))
    if missing:
        raise WeightsError(f'GARIC weights file {path} lacks {missing}')
    not_numbers = sorted(k for k in want if not np.issubdtype(got[k].dtype, np.number))
    if not_numbers:
        raise WeightsError(f'GARIC weights file {path}: {not_numbers} are not numbers')
    fmt = got['format'].ravel()
    if fmt.size != 1 or int(fmt[0]) != FORMAT:
        raise WeightsError(f'GARIC weights file {path} has format {fmt.tolist()}, '
                           f'expected [{FORMAT}]')
    for key, arr in want.items():
        if key == 'format':
            continue
        if got[key].shape != arr.shape:
            raise WeightsError(f'GARIC weights file {path}: {key} has shape {got[key].shape}, '
                               f'the rule base needs {arr.shape}')
        if not np.all(np.isfinite(got[key])):
            raise WeightsError(f'GARIC weights file {path}: {key} holds non-finite values')
    for key, arr in want.items():
        if key != 'format':
            arr[...] = got[key]
