"""What serializing and reading one per-period message costs, rclpy's message objects against wire.

    .venv/bin/python bench/wire_cost.py [--repeat 5000]

For each message the simulator publishes every period (a state of random values), the time to
build the rclpy message and serialize it (`messages.*_msg` + `serialize_message`, what
publishing a message object does before the middleware) against `wire`'s encoder, and the time
to read the serialized bytes (`deserialize_message`, what a subscription does) against
`wire.decode`'s view; microseconds per message, one core, no middleware.
"""

import argparse
import timeit

from biped_sim.model.description import NUM_JOINTS
from biped_sim.physics.robot_state import RobotState, SoleWrench
from biped_sim.ros import messages as rm
from biped_sim.ros import wire
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

T_NS = 123_456_000


def random_state(seed: int = 0) -> RobotState:
    """Return a state of random values (unit quaternions where one is expected)."""
    rng = np.random.default_rng(seed)

    def quat():
        q = rng.normal(size=4)
        return q / np.linalg.norm(q)
    sole = {s: SoleWrench(rng.normal(size=3), rng.normal(size=3), rng.normal(size=3), quat())
            for s in ('left', 'right')}
    n = NUM_JOINTS
    return RobotState(1.0, rng.normal(size=n), rng.normal(size=n), rng.normal(size=n),
                      rng.normal(size=3), quat(), rng.normal(size=3), rng.normal(size=3), quat(),
                      rng.normal(size=3), rng.normal(size=3), sole, False)


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--repeat', type=int, default=5000)
    args = ap.parse_args()
    if not wire.FAST:
        raise SystemExit('wire.FAST is off with this middleware: nothing to compare')
    state = random_state()
    both = (lambda: [serialize_message(m) for m in rm.wrench_msgs(state, T_NS).values()])
    cases = {  # name: (message objects serialized, wire's bytes, the type, one message's bytes)
        'JointState (/joint_states)': (
            lambda: serialize_message(rm.joint_state_msg(state, T_NS)),
            lambda: wire.joint_state(state, T_NS)),
        'WrenchStamped, both soles (decoding: one)': (
            both, lambda: wire.wrenches(state, T_NS)),
        'Imu (/imu)': (lambda: serialize_message(rm.imu_msg(state, T_NS)),
                       lambda: wire.imu(state, T_NS)),
        'Odometry (/ground_truth/odom)': (lambda: serialize_message(rm.odom_msg(state, T_NS)),
                                          lambda: wire.odometry(state, T_NS)),
        'Clock (/clock)': (lambda: serialize_message(rm.clock_msg(T_NS)),
                           lambda: wire.clock(T_NS)),
    }
    kinds = dict(zip(cases, (JointState, WrenchStamped, Imu, Odometry, Clock)))

    def us(fn) -> float:
        return timeit.timeit(fn, number=args.repeat) / args.repeat * 1e6

    print('| message | build + serialize [us] | wire encoder [us] | deserialize_message [us] '
          '| wire.decode [us] |')
    print('| --- | --- | --- | --- | --- |')
    for name, (serialize, encode) in cases.items():
        kind, data = kinds[name], encode()
        data = data['left'] if isinstance(data, dict) else data
        print(f'| {name} | {us(serialize):.1f} | {us(encode):.1f} | '
              f'{us(lambda: deserialize_message(data, kind)):.1f} | '
              f'{us(lambda: wire.decode(kind, data)):.1f} |', flush=True)


if __name__ == '__main__':
    main()
