"""Save and load GARIC's learned parameters: an .npz of plain float arrays, no pickle.

Layout (format 2): ``format`` (int array, 2), ``aen_a`` (H, n+1), ``aen_b`` (n+1,), ``aen_c``
(H,), and for each action axis k ``asn{k}_labels`` (L_k, 3) antecedent labels (centre, left and
right spread; open sides stored as 1e9), ``asn{k}_outputs`` (M_k, 3) consequent labels and
``asn{k}_rules`` (R_k, W_k + 1) the rule table the labels belong to: per rule the indices of its
antecedent labels (-1 where a rule has fewer) and of its consequent. The labels are stored in
the order the rule-base file lists them, so weights loaded into a file whose labels are listed
in another order (or whose rules differ) would scramble the controller: the table is compared
and such a file refused. Format 1 files (without the table) still load, unchecked.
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

FORMAT = 2
#: Formats this version reads; 1 has no rule tables (`asn{k}_rules`) to check.
READABLE_FORMATS = (1, 2)


class WeightsError(RuntimeError):
    """A weights file that cannot be used (the message says which and why)."""


def rule_table(asn) -> np.ndarray:
    """Return an ASN's rules as label indices: antecedents (-1 where unused), consequent."""
    return np.concatenate([np.where(asn.mask, asn.ante, -1), asn.consequent[:, None]],
                          axis=1).astype(np.int64)


def _arrays(agent: Garic) -> dict:
    out = {'format': np.array([FORMAT]), 'aen_a': agent.aen.a, 'aen_b': agent.aen.b,
           'aen_c': agent.aen.c}
    for k, asn in enumerate(agent.asns):
        out[f'asn{k}_labels'] = asn.labels
        out[f'asn{k}_outputs'] = asn.out_labels
        out[f'asn{k}_rules'] = rule_table(asn)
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
    if 'format' not in got:
        raise WeightsError(f'GARIC weights file {path} has no format')
    fmt = got['format'].ravel()
    if (fmt.size != 1 or not np.issubdtype(fmt.dtype, np.integer)
            or int(fmt[0]) not in READABLE_FORMATS):
        raise WeightsError(f'GARIC weights file {path} has format {fmt.tolist()}, '
                           f'expected one of {list(READABLE_FORMATS)}')
    if int(fmt[0]) == 1:
        want = {k: v for k, v in want.items() if not k.endswith('_rules')}
    missing = sorted(set(want) - set(got))
    if missing:
        raise WeightsError(f'GARIC weights file {path} lacks {missing}')
    not_numbers = sorted(k for k in want if not np.issubdtype(got[k].dtype, np.number))
    if not_numbers:
        raise WeightsError(f'GARIC weights file {path}: {not_numbers} are not numbers')
    for key, arr in want.items():
        if key == 'format':
            continue
        if got[key].shape != arr.shape:
            raise WeightsError(f'GARIC weights file {path}: {key} has shape {got[key].shape}, '
                               f'the rule base needs {arr.shape}')
        if not np.all(np.isfinite(got[key])):
            raise WeightsError(f'GARIC weights file {path}: {key} holds non-finite values')
        if key.endswith('_rules') and not np.array_equal(got[key], arr):
            raise WeightsError(
                f'GARIC weights file {path}: its rule table ({key}) differs from the rule '
                "base's (other rules, rules or labels listed in another order): these "
                'weights belong to another rule-base file')
    for key, arr in want.items():
        if key != 'format' and not key.endswith('_rules'):
            arr[...] = got[key]
