"""Record an in-process trial as the graph's topics: in memory, and optionally to a bag.

`Recorder` is a trial's `compensator` (see `trials.run_trial`). Per control period it passes
the state on to an optional `CompensatorHook` (P2), keeps the series the study measures, and
writes the messages the ROS graph would publish for that state, stamped with its time:
/joint_states, /tracking/reference, /zmp (when a sole is loaded), /zmp/nominal,
/ground_truth/odom (every `ODOM_EVERY` periods: its covariances make it the largest message)
and, with a compensator, /garic/torque and /garic/reinforcement. Figures drawn from the bag
and from the memory are the same series (`biped_control.study.report` reads both).
"""

from typing import Dict, List, Optional, Sequence, Tuple, Union

from biped_control.dynamics.measured_zmp import zmp_xy_or_nan
from biped_control.dynamics.support_polygon import zmp_margin_m
from biped_control.study.garic_trials import CompensatorHook
from biped_sim.model.description import sole_size_m
from biped_sim.model.transforms import rotation_from_quat
from biped_sim.physics.push import Push
from biped_sim.physics.sole_wrench import ZmpEstimate
from biped_sim.ros import messages as rm
from biped_sim.ros import topics, wire
from biped_sim.ros.bag import BagWriter
import numpy as np
from rclpy.serialization import serialize_message

ODOM_EVERY = 10
#: Topic -> ROS type of everything a Recorder writes.
RECORDED_TOPICS: Dict[str, str] = {name: topics.GRAPH_TOPIC_TYPES[name] for name in (
    topics.JOINT_STATES, topics.TRACKING_REFERENCE, topics.ZMP, topics.ZMP_NOMINAL,
    topics.GROUND_TRUTH_ODOM, topics.GARIC_TORQUE, topics.GARIC_REINFORCEMENT)}


class MessageBuffer:
    """A bag in memory: what a shared walk-in recorded, for each trial's bag (`continue_into`)."""

    def __init__(self):
        """Start empty."""
        self.topics: Dict[str, str] = {}
        self.messages: List[Tuple[str, int, bytes]] = []

    def add_topic(self, name: str, kind: str) -> None:
        """Declare a topic, as `BagWriter.add_topic`."""
        self.topics[name] = kind

    def write(self, name: str, t_ns: int, data: bytes) -> None:
        """Keep a serialized message, as `BagWriter.write`."""
        self.messages.append((name, t_ns, data))


class Recorder:
    """Records every control period of a trial (and adds P2 if it has a compensator hook)."""

    def __init__(self, hook: Optional[CompensatorHook] = None,
                 bag: Union[BagWriter, MessageBuffer, None] = None):
        """Record into memory, and into `bag` if given (its topics are declared here)."""
        self.hook = hook
        self.bag = bag
        if bag is not None:
            for name, kind in RECORDED_TOPICS.items():
                if hook is not None or not name.startswith('/garic'):
                    bag.add_topic(name, kind)
        self.t_s: List[float] = []
        self.zmp_m: List[np.ndarray] = []
        self.zmp_nominal_m: List[np.ndarray] = []
        self.q_error_rad: List[np.ndarray] = []
        self.base_m: List[np.ndarray] = []
        self.margin_m: List[float] = []       # the ZMP's stability margin (NaN: no ZMP)

    @property
    def posture_offset(self):
        """Return the hook's latest posture offset (dq0, dq0_dot), or None."""
        return None if self.hook is None else self.hook.posture_offset

    def continue_into(self, bag: BagWriter) -> None:
        """Write what the `MessageBuffer` this recorded into holds to `bag`, then record there."""
        if not isinstance(self.bag, MessageBuffer):
            raise ValueError('only a recorder into a MessageBuffer continues into a bag')
        for name, kind in self.bag.topics.items():
            bag.add_topic(name, kind)
        for message in self.bag.messages:
            bag.write(*message)
        self.bag = bag

    def add_pushes(self, pushes: Sequence[Push]) -> None:
        """Record the trial's pushes as the messages /biped_sim/push would carry."""
        if self.bag is not None and pushes:
            self.bag.add_topic(topics.PUSH, topics.GRAPH_TOPIC_TYPES[topics.PUSH])
            for push in pushes:
                self._write(topics.PUSH, push.start_ns, rm.push_msg(push))

    def _write(self, name: str, t_ns: int, msg) -> None:
        """Write a message, or one `wire` serialized, to the bag."""
        if self.bag is not None:
            self.bag.write(name, t_ns, msg if isinstance(msg, bytes) else serialize_message(msg))

    def __call__(self, t_s: float, state, out, zmp_estimate: ZmpEstimate) -> Dict[str, float]:
        """Record this state and return P2 by joint name (empty without a compensator)."""
        t_ns = rm.seconds_to_ns(t_s)
        ref = out.reference
        n_before = len(self.hook.rows) if self.hook else 0
        tau = self.hook(t_s, state, out, zmp_estimate) if self.hook else {}
        zmp = zmp_xy_or_nan(zmp_estimate)
        self.t_s.append(t_s)
        self.zmp_m.append(zmp)
        self.zmp_nominal_m.append(np.asarray(ref.zmp_nominal_m, float))
        self.q_error_rad.append(ref.q - state.q_rad)
        self.base_m.append(np.asarray(state.base_position_world_m, float))
        self.margin_m.append(zmp_margin_m(zmp, [
            (w.sole_position_world_m, rotation_from_quat(w.sole_quat_world_xyzw))
            for side, w in state.sole_wrenches.items() if zmp_estimate.in_contact[side]],
            sole_size_m()))
        if self.bag is None:
            return tau
        self._write(topics.JOINT_STATES, t_ns, wire.joint_state(state, t_ns))
        self._write(topics.TRACKING_REFERENCE, t_ns, wire.reference(t_ns, ref.q, ref.qd))
        if np.all(np.isfinite(zmp)):
            self._write(topics.ZMP, t_ns, wire.point(t_ns, zmp))
        self._write(topics.ZMP_NOMINAL, t_ns, wire.point(t_ns, ref.zmp_nominal_m))
        if (len(self.t_s) - 1) % ODOM_EVERY == 0:
            self._write(topics.GROUND_TRUTH_ODOM, t_ns, wire.odometry(state, t_ns))
        if self.hook is not None and len(self.hook.rows) > n_before:
            last = self.hook.last
            self._write(topics.GARIC_TORQUE, t_ns,
                        wire.p2(t_ns, last.tau_nm, last.recovery_offset))
            self._write(topics.GARIC_REINFORCEMENT, t_ns, wire.vector(
                t_ns, (last.reinforcement, last.internal_reinforcement, last.value)))
        return tau
