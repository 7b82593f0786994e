"""config/biped.yaml and the parameter specs agree, and validation names the bad parameter."""

import math
from pathlib import Path

from biped_sim.params import ParameterError, ParamSpec, SHARED_PARAMS, validate_all
from biped_sim.sim_params import SIM_PARAMS
import pytest
import yaml

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'biped.yaml'


def load():
    return yaml.safe_load(CONFIG.read_text(encoding='utf-8'))


def test_shared_keys_live_under_the_wildcard_section():
    shared = load()['/**']['ros__parameters']
    assert shared == {s.name: s.default for s in SHARED_PARAMS}


def test_sim_section_matches_the_spec_defaults():
    section = load()['biped_sim']['ros__parameters']
    own = [s for s in SIM_PARAMS if s not in SHARED_PARAMS]
    # Empty lists cannot be written in a ROS params file: those stay unset (commented) there.
    expected = {s.name: s.default for s in own if s.default != []}
    assert section == expected
    text = CONFIG.read_text(encoding='utf-8')
    for s in own:
        if s.default == []:
            assert f'# {s.name}:' in text, s.name


def test_yaml_values_validate():
    cfg = load()
    values = {**cfg['/**']['ros__parameters'], **cfg['biped_sim']['ros__parameters']}
    validate_all(SIM_PARAMS, values)


@pytest.mark.parametrize('spec, value, ok', [
    (ParamSpec('a', 1.0, 'float', '', 0.0, 2.0), 3, False),
    (ParamSpec('a', 1.0, 'float', '', 0.0, 2.0), 2, True),
    (ParamSpec('a', 1.0, 'float', '', 0.0, 2.0), math.nan, False),
    (ParamSpec('a', 1.0, 'float', '', 0.0, 2.0), True, False),
    (ParamSpec('a', 1, 'int', '', 0, 5), 2.5, False),
    (ParamSpec('a', 'x', 'str', '', choices=('x', 'y')), 'z', False),
    (ParamSpec('a', True, 'bool', ''), 1, False),
    (ParamSpec('a', [], 'float_list', '', length=(0, 2)), [1.0, math.inf], False),
    (ParamSpec('a', [], 'float_list', '', length=(0, 2)), [1.0, 2.0, 3.0], False),
    (ParamSpec('a', [], 'float_list', '', length=(0, 2)), [1, 2], True),
])
def test_validation(spec, value, ok):
    if ok:
        spec.validate(value)
    else:
        with pytest.raises(ParameterError, match="parameter 'a'"):
            spec.validate(value)


def test_integer_given_for_a_float_becomes_a_float():
    spec = next(s for s in SHARED_PARAMS if s.name == 'slope_sagittal_deg')
    value = spec.validate(3)
    assert value == 3.0 and isinstance(value, float)
