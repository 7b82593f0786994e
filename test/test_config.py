"""config/biped.yaml and the parameter specs agree, and validation names the bad parameter."""

import math
from pathlib import Path
import shutil

from biped_control.nodes.garic_node import GARIC_PARAMS
from biped_control.nodes.mux_node import MUX_PARAMS
from biped_control.nodes.tracking_node import TRACKING_PARAMS
from biped_control.nodes.zmp_node import ZMP_PARAMS
from biped_control.tracking.law_params import TRACKING_LAW_PARAMS
from biped_sim.ros.param_specs import ParameterError, ParamSpec, SHARED_PARAMS, validate_all
from biped_sim.ros.sim_params import SIM_PARAMS
import pytest
import yaml

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'biped.yaml'


def load():
    return yaml.safe_load(CONFIG.read_text(encoding='utf-8'))


NODES = {'biped_sim': SIM_PARAMS, 'zmp_estimator': ZMP_PARAMS,
         'tracking_controller': TRACKING_PARAMS, 'torque_mux': MUX_PARAMS,
         'garic_compensator': GARIC_PARAMS}


def wildcard():
    return load()['/**']['ros__parameters']


def test_the_file_has_only_the_wildcard_section():
    # A node-name section would win over a plain -p on the command line (rcl resolves the
    # node's own section after the wildcard), so every key lives under /**.
    assert list(load()) == ['/**']


@pytest.mark.parametrize('node', sorted(NODES))
def test_every_node_default_is_in_the_file(node):
    values = wildcard()
    text = CONFIG.read_text(encoding='utf-8')
    for s in NODES[node]:
        if s.default == []:
            # Empty lists cannot be written in a ROS params file: those stay commented there.
            assert f'# {s.name}:' in text and s.name not in values, s.name
        else:
            assert values[s.name] == s.default, (node, s.name)


def test_the_file_holds_nothing_no_node_declares():
    declared = {s.name for specs in NODES.values() for s in specs}
    assert set(wildcard()) <= declared


def test_a_name_two_nodes_declare_has_one_default():
    defaults = {}
    for specs in NODES.values():
        for s in specs:
            assert defaults.setdefault(s.name, s.default) == s.default, s.name


@pytest.mark.parametrize('node', sorted(NODES))
def test_yaml_values_validate(node):
    validate_all(NODES[node], wildcard())


def test_every_node_reads_the_shared_keys():
    for specs in NODES.values():
        assert all(s in specs for s in SHARED_PARAMS)


def test_the_tracking_law_is_read_by_both_nodes_that_run_it():
    assert all(s in TRACKING_PARAMS and s in GARIC_PARAMS for s in TRACKING_LAW_PARAMS)


def test_an_unknown_override_is_reported_with_the_nearest_name():
    from biped_sim.ros.declare import unknown_override_warnings
    declared = {s.name for s in SIM_PARAMS} | {'use_sim_time'}
    # 'garic_wait_s' is the mux's: silent, the same file feeds every node.
    warnings = unknown_override_warnings(declared, {'steping', 'garic_wait_s', 'stepping',
                                                    'zzz_nothing_like_it'})
    assert len(warnings) == 2
    assert "'steping'" in warnings[0] and "did you mean 'stepping'" in warnings[0]
    assert "'zzz_nothing_like_it'" in warnings[1] and 'did you mean' not in warnings[1]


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
    from biped_control.gait.footsteps import GaitParams
    defaults = GaitParams()
    shared = {s.name: s.default for s in SHARED_PARAMS}
    for name in ('steps', 'step_length_m', 'step_time_s', 'double_support_fraction',
                 'swing_clearance_m', 'com_height_m'):
        assert shared[name] == getattr(defaults, name), name


def test_ranges_are_in_the_descriptors(harness):
    # `ros2 param describe` shows them as ranges, not only as text.
    from biped_control.nodes.scenario_sim_node import ScenarioSimNode
    sim = harness.add(ScenarioSimNode)
    tilt = sim.describe_parameter('fall_tilt_deg')
    assert (tilt.floating_point_range[0].from_value, tilt.floating_point_range[0].to_value) == \
        (0.0, 180.0)
    solver = sim.describe_parameter('solver_iterations')
    assert (solver.integer_range[0].from_value, solver.integer_range[0].to_value) == (1, 5000)
    assert not sim.describe_parameter('stepping').floating_point_range


def test_a_runtime_parameter_set_is_refused_with_a_reason(harness):
    # The nodes read their parameters once: a runtime set must not be answered successful.
    from biped_control.nodes.mux_node import TorqueMuxNode
    from rclpy.parameter import Parameter
    mux = harness.add(TorqueMuxNode)
    result = mux.set_parameters([Parameter('garic_wait_s', Parameter.Type.DOUBLE, -1.0)])[0]
    assert not result.successful and 'read-only' in result.reason
    assert mux.get_parameter('garic_wait_s').value == 0.05


def test_the_nodes_page_and_the_readme_table_are_what_the_nodes_declare():
    # docs/nodes.md and the README's node table are generated from the nodes and their specs.
    import importlib.util
    path = CONFIG.parents[1] / 'docs' / 'make_nodes_md.py'
    spec = importlib.util.spec_from_file_location('make_nodes_md', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    page, table = module.render_both()
    assert module.PAGE.read_text(encoding='utf-8') == page, \
        'docs/nodes.md is out of date: run docs/make_nodes_md.py'
    assert module.README.read_text(encoding='utf-8') == module.readme_with(table), \
        "README.md's node table is out of date: run docs/make_nodes_md.py"


def test_every_parameter_has_a_value_and_a_dump_round_trips(tmp_path):
    # As `ros2 param dump` then `--params-file`: every declared parameter has a value (none
    # 'not set'), and the dumped file gives the node the same parameters.
    from biped_control.nodes.garic_node import GaricNode
    from biped_control.nodes.mux_node import TorqueMuxNode
    from biped_control.nodes.scenario_sim_node import ScenarioSimNode
    from biped_control.nodes.tracking_node import TrackingNode
    from biped_control.nodes.zmp_node import ZmpEstimatorNode
    from biped_sim.nodes.bag_recorder_node import BagRecorderNode
    from biped_sim.ros.harness import GraphHarness
    from rclpy.parameter import Parameter
    nodes = (ScenarioSimNode, ZmpEstimatorNode, TrackingNode, GaricNode, TorqueMuxNode,
             BagRecorderNode)
    given = {BagRecorderNode: {'output': str(tmp_path / 'bag')}}
    dumped = {}
    with GraphHarness() as h:
        for cls in nodes:
            node = h.add(cls, given.get(cls, {}))
            values = {}
            for name, param in node._parameters.items():
                assert param.type_ != Parameter.Type.NOT_SET, (node.get_name(), name)
                value = param.value
                values[name] = list(value) if hasattr(value, 'tolist') or isinstance(
                    value, (list, tuple)) else value
            dumped[cls] = (node.get_name(), values, dict(node.p))
    shutil.rmtree(tmp_path / 'bag')         # the recorder writes a new bag at the same path
    path = tmp_path / 'dump.yaml'
    path.write_text(yaml.safe_dump({name: {'ros__parameters': values}
                                    for name, values, _ in dumped.values()}))
    with GraphHarness(args=['--ros-args', '--params-file', str(path)]) as h:
        for cls in nodes:
            assert h.add(cls).p == dumped[cls][2], cls.__name__
