"""config/biped.yaml and the parameter specs agree, and validation names the bad parameter."""

import math
from pathlib import Path

from biped_control.garic_node import GARIC_PARAMS
from biped_control.mux_node import MUX_PARAMS
from biped_control.tracking_node import TRACKING_PARAMS
from biped_control.tracking_params import TRACKING_LAW_PARAMS
from biped_control.zmp_node import ZMP_PARAMS
from biped_sim.params import ParameterError, ParamSpec, SHARED_PARAMS, validate_all
from biped_sim.sim_params import SIM_PARAMS
import pytest
import yaml

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'biped.yaml'


def load():
    return yaml.safe_load(CONFIG.read_text(encoding='utf-8'))


#: The wildcard section: every node's keys, and the tracking law's (two nodes run it).
WILDCARD = SHARED_PARAMS + TRACKING_LAW_PARAMS


def test_shared_keys_live_under_the_wildcard_section():
    shared = load()['/**']['ros__parameters']
    assert shared == {s.name: s.default for s in WILDCARD}


def section(cfg, node):
    return (cfg.get(node) or {}).get('ros__parameters', {})


NODES = {'biped_sim': SIM_PARAMS, 'zmp_estimator': ZMP_PARAMS,
         'tracking_controller': TRACKING_PARAMS, 'torque_mux': MUX_PARAMS,
         'garic_compensator': GARIC_PARAMS}


@pytest.mark.parametrize('node', sorted(NODES))
def test_node_sections_match_the_spec_defaults(node):
    own_section = section(load(), node)
    own = [s for s in NODES[node] if s not in WILDCARD]
    # Empty lists cannot be written in a ROS params file: those stay unset (commented) there.
    expected = {s.name: s.default for s in own if s.default != []}
    assert own_section == expected
    text = CONFIG.read_text(encoding='utf-8')
    for s in own:
        if s.default == []:
            assert f'# {s.name}:' in text, s.name


@pytest.mark.parametrize('node', sorted(NODES))
def test_yaml_values_validate(node):
    cfg = load()
    values = {**cfg['/**']['ros__parameters'], **section(cfg, node)}
    validate_all(NODES[node], values)


def test_every_node_reads_the_shared_keys():
    for specs in NODES.values():
        assert all(s in specs for s in SHARED_PARAMS)


def test_the_tracking_law_is_read_by_both_nodes_that_run_it():
    assert all(s in TRACKING_PARAMS and s in GARIC_PARAMS for s in TRACKING_LAW_PARAMS)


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


def test_shared_gait_defaults_are_the_gait_generator_defaults():
    from biped_control.footsteps import GaitParams
    defaults = GaitParams()
    shared = {s.name: s.default for s in SHARED_PARAMS}
    for name in ('steps', 'step_length_m', 'step_time_s', 'double_support_fraction',
                 'swing_clearance_m', 'com_height_m'):
        assert shared[name] == getattr(defaults, name), name


def test_a_runtime_parameter_set_is_refused_with_a_reason(harness):
    # The nodes read their parameters once: a runtime set must not be answered successful.
    from biped_control.mux_node import TorqueMuxNode
    from rclpy.parameter import Parameter
    mux = harness.add(TorqueMuxNode)
    result = mux.set_parameters([Parameter('garic_wait_s', Parameter.Type.DOUBLE, -1.0)])[0]
    assert not result.successful and 'read-only' in result.reason
    assert mux.get_parameter('garic_wait_s').value == 0.05
