"""``NAME=VALUE`` command-line overrides of a dataclass's fields: one parser for every tool.

The value is read as the type of the field's default: ``true``/``false`` for a bool (any
case), an int, a float or a string. Used by ``biped_cartpole --rate``, bench/posture_learning.py
``--rate`` (`learner.Rates`) and bench/push_recovery.py ``--recovery-param``
(`step_recovery.RecoveryParams`).
"""

import argparse
from dataclasses import fields
from typing import Tuple


class OverrideError(argparse.ArgumentTypeError, ValueError):
    """A malformed or unknown override; argparse prints its message as it is."""


def parse_override(cls: type, item: str, option: str) -> Tuple[str, object]:
    """Return (name, value) of `item` = ``NAME=VALUE``, a field of the dataclass `cls`.

    Args:
        cls: a dataclass whose fields all have defaults (`cls()` builds it); only its bool,
            int, float and str fields can be set.
        item: the command-line text.
        option: the option's name, for the message (e.g. ``--rate``).

    Raises:
        OverrideError: naming the item, for a missing ``=``, an unknown field or a value of the
            wrong type.
    """
    name, sep, text = item.partition('=')
    defaults = cls()
    names = sorted(f.name for f in fields(cls)
                   if type(getattr(defaults, f.name)) in (bool, int, float, str))
    if not sep or name not in names:
        raise OverrideError(f'{option} {item!r}: expected NAME=VALUE, NAME one of {names}')
    kind = type(getattr(defaults, name))
    if kind is bool:
        if text.lower() not in ('true', 'false'):
            raise OverrideError(f'{option} {item!r}: {name} is true or false')
        return name, text.lower() == 'true'
    try:
        return name, kind(text)
    except ValueError:
        raise OverrideError(f'{option} {item!r}: {text!r} is not of type {kind.__name__}'
                            ) from None
