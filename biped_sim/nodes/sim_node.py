"""The simulator node: publishes the sensors each control period and applies torque commands.

``ros2 run biped_garic biped_sim`` runs it with the controllers' scenarios
(`biped_control.nodes.scenario_sim_node`; parameters: config/biped.yaml, its biped_sim keys).
This class knows a scenario only as a `SimScenario` handed to it by `scenario_source`, so that
the simulator never imports the controllers.
"""

import time
from typing import Callable, Optional

from biped_sim.model.description import urdf_path
from biped_sim.physics.bullet_client import quiet_client
from biped_sim.physics.initial_state import SimScenario
from biped_sim.physics.plant import BipedPhysics
from biped_sim.physics.push import make_push, PushRejected, PushSchedule
from biped_sim.ros import messages as rm
from biped_sim.ros import topics, wire
from biped_sim.ros.declare import declare_validated
from biped_sim.ros.pubsub import latched_qos, make_publisher, make_subscription, make_timer
from biped_sim.ros.sim_params import config_from_params, initial_state_from_params, SIM_PARAMS
from biped_sim.ros.tf_broadcast import TfBroadcaster
from biped_sim.stepping.command import (CommandGate, CommandRejected, PREVIOUS_EPISODE,
                                        REJECT_REASONS)
from biped_sim.stepping.deviation import DeviationSchedule
from biped_sim.stepping.policy import Fallback, SteppingPolicy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
import pybullet
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

DIAGNOSTIC_NAME = 'biped_sim: safety'


class SimNode(Node):
    """Thin ROS wrapper around the simulator's cores.

    `BipedPhysics` steps as `SteppingPolicy` decides; `CommandGate` checks the commands,
    `DeviationSchedule` and `PushSchedule` say when a deviation or a push acts.
    """

    def __init__(self, scenario_source: Optional[Callable[[dict], SimScenario]] = None,
                 **kwargs):
        """Declare and validate parameters, build the world, publish the initial state.

        Args:
            scenario_source: validated parameters -> the `SimScenario` they name; needed for
                `initial_state` 'scenario' (None: only 'standing' and 'custom' are possible).
            kwargs: passed to rclpy's Node.
        """
        super().__init__('biped_sim', **kwargs)
        self.p = declare_validated(self, SIM_PARAMS)
        config = config_from_params(self.p)
        self.scenario = (scenario_source(self.p) if scenario_source is not None
                         and self.p['initial_state'] == 'scenario' else None)
        self.initial = initial_state_from_params(self.p, config, self.scenario)
        mode = pybullet.GUI if self.p['gui'] else pybullet.DIRECT
        self.physics = BipedPhysics(config, quiet_client(mode))
        self.gate = CommandGate(self.physics.effort_limit_nm)
        self.fallback_effort_nm = self.p['fallback_effort_fraction'] * self.physics.effort_limit_nm
        self.fallback = Fallback(self.p['fallback'])
        self.period_ns = config.control_period_ns
        self.stepping = SteppingPolicy(
            self.p['stepping'] == 'lockstep', self.period_ns, self.p['command_timeout_s'],
            self.p['realtime_hold_s'], self.p['hold_until_first_command'], self.gate.counters)
        self.deviation = DeviationSchedule(self.scenario)

        self.pub_clock = make_publisher(self, ClockMsg, topics.CLOCK, 10)
        self.pub_joints = make_publisher(self, JointState, topics.JOINT_STATES, 10)
        self.pub_wrench = {s: make_publisher(self, WrenchStamped, t, 10)
                           for s, t in topics.FOOT_WRENCH.items()}
        self.pub_imu = make_publisher(self, Imu, topics.IMU, 10)
        self.pub_odom = make_publisher(self, Odometry, topics.GROUND_TRUTH_ODOM, 10)
        self.pub_diag = make_publisher(self, DiagnosticArray, topics.DIAGNOSTICS, 10)
        latched = latched_qos()
        self.pub_episode = make_publisher(self, Time, topics.EPISODE_START, latched)
        # Once, latched: what RViz and robot_state_publisher read the robot from.
        self.tf = TfBroadcaster(self, rm.seconds_to_ns(self.p['tf_period_s']))
        self.pub_description = make_publisher(self, String, topics.ROBOT_DESCRIPTION, latched)
        self.pub_description.publish(String(data=urdf_path().read_text(encoding='utf-8')))
        make_subscription(self, JointState, topics.JOINT_TORQUE_CMD, self._on_command, 10,
                          report_incompatible_qos=True, view=True)
        self.pushes = PushSchedule()
        self.push_counts = {'pushes_accepted': 0, 'pushes_rejected': 0}
        self.last_push = 'none'
        make_subscription(self, WrenchStamped, topics.PUSH, self._on_push, 10)
        self.create_service(Trigger, '~/reset', self._on_reset)

        # Timers run on the steady clock: the sim is the time source and must not wait on itself.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self.stepping.lockstep:
            make_timer(self, min(self.p['command_timeout_s'] / 5.0, 0.05), self._watchdog,
                       steady)
        else:
            make_timer(self, config.control_period_s, self._realtime_tick, steady)
        make_timer(self, self.p['diagnostics_period_s'], self.publish_diagnostics, steady)

        self.reported_fall = False
        self.physics.reset(self.initial, t_s=0.0)
        self._apply_deviation_if_due()
        self.pub_episode.publish(rm.time_msg(self.t_ns))
        self._publish_state()
        self.stepping.start(time.monotonic())
        self.get_logger().info(
            f"{self.p['stepping']} stepping, control period {config.control_period_s * 1e3:g} ms, "
            f'physics {config.physics_dt_s * 1e3:g} ms, slope {config.slope_sagittal_deg:g} deg '
            f'sagittal / {config.slope_frontal_deg:g} deg frontal')

    @property
    def t_ns(self) -> int:
        """Sim time of the state being answered [ns]."""
        return self.stepping.t_ns

    def _publish_state(self) -> None:
        state = self.physics.state()
        t = self.t_ns
        for side, data in wire.wrenches(state, t).items():
            self.pub_wrench[side].publish(data)
        self.pub_imu.publish(wire.imu(state, t))
        self.pub_joints.publish(wire.joint_state(state, t))
        # After what the tracking controller waits for (it closes the loop): the rest.
        self.pub_odom.publish(wire.odometry(state, t))
        self.pub_clock.publish(wire.clock(t))
        self.tf.maybe_publish(state, t)
        self.stepping.published(time.monotonic())
        if state.fallen and not self.reported_fall:
            self.reported_fall = True
            self.get_logger().warning(f'the robot has fallen at t = {t * 1e-9:.3f} s')
            self.publish_diagnostics()

    def _advance(self, tau: Optional[np.ndarray], publish: bool = True) -> None:
        """Step one control period with `tau`, or the fallback when None; publish."""
        self.physics.set_external_wrenches(self.pushes.wrenches_at(self.t_ns))
        if tau is None:
            self.gate.counters['fallback_steps'] += 1
            pose = self.fallback.target(self.physics.state().q_rad)
            if pose is None:
                self.physics.brake(self.fallback_effort_nm)
            else:
                self.physics.hold(pose, self.fallback_effort_nm)
        else:
            self.fallback.clear()
            self.physics.step(tau)
        self.stepping.stepped()
        self._apply_deviation_if_due()
        if publish:
            self._publish_state()

    def _apply_deviation_if_due(self) -> None:
        applied = self.deviation.apply_if_due(self.physics, self.stepping.t_episode_s())
        if applied is None:
            return
        self.get_logger().info(
            f'scenario deviation applied at t = {self.t_ns * 1e-9:.3f} s: max |dq| '
            f'{np.degrees(np.max(np.abs(applied))):.2f} deg over {applied.size} joints')

    def _on_command(self, msg: JointState) -> None:
        stamp = rm.stamp_ns(msg.header.stamp)
        oldest, newest = self.stepping.accepted_stamps()
        try:
            tau = self.gate.accept(list(msg.name), list(msg.effort), stamp, oldest, newest,
                                   self.stepping.episode_start_ns)
        except CommandRejected as err:
            if err.reason == PREVIOUS_EPISODE:
                # The answer to a state of the episode a reset just ended: expected, counted.
                self.get_logger().debug(f'dropped a command of the previous episode: {err}')
                return
            self.get_logger().error(f'rejected torque command: {err}',
                                    throttle_duration_sec=1.0)
            self.publish_diagnostics()
            return
        now = self.stepping.on_command(tau, stamp)
        if now is not None:
            self._advance(now)

    def _on_push(self, msg: WrenchStamped) -> None:
        f, m = msg.wrench.force, msg.wrench.torque
        try:
            push = make_push(msg.header.frame_id, (f.x, f.y, f.z), (m.x, m.y, m.z),
                             rm.stamp_ns(msg.header.stamp), self.p['push_duration_s'],
                             self.t_ns, self.physics.link_index)
        except PushRejected as err:
            self.push_counts['pushes_rejected'] += 1
            self.get_logger().error(f'rejected push: {err}')
            self.publish_diagnostics()
            return
        self.pushes.add(push)
        self.push_counts['pushes_accepted'] += 1
        self.last_push = push.words()
        self.get_logger().info(f'push scheduled: {self.last_push}')
        self.publish_diagnostics()

    def _watchdog(self) -> None:
        action = self.stepping.watchdog(time.monotonic())
        if action == 'missed':
            # Lockstep never steps without the command: sim time waits (a stalled or dead
            # controller freezes the world rather than changing its trajectory).
            self.get_logger().warning(
                f'no valid command for t = {self.t_ns * 1e-9:.3f} s within '
                f"{self.p['command_timeout_s']:g} s of wall time: waiting (sim time stands "
                'still), state sent again', throttle_duration_sec=5.0)
        if action != 'none':
            self._publish_state()

    def _realtime_tick(self) -> None:
        plan = self.stepping.realtime_tick(time.monotonic())
        if plan.newly_dropped:
            self.get_logger().warning(
                f'realtime stepping fell more than {self.stepping.pacer.max_catch_up} periods '
                'behind the wall clock: that sim time is dropped', throttle_duration_sec=1.0)
        if plan.stale:
            self.get_logger().warning(
                f'torque command older than {self.p["realtime_hold_s"]:g} s: '
                f'{self.fallback.words()}', throttle_duration_sec=1.0)
        if plan.republish:
            self._publish_state()
        # A late tick catches up the periods it missed; only the last state is published.
        for k, tau in enumerate(plan.commands):
            self._advance(tau, publish=k == len(plan.commands) - 1)

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response):
        # Sim time keeps increasing across resets so /clock never jumps backwards.
        self.stepping.reset(time.monotonic())
        self.physics.reset(self.initial, t_s=self.t_ns * 1e-9)
        self.reported_fall = False
        self.fallback.clear()
        self.pushes.clear()
        self.deviation.restart()
        self._apply_deviation_if_due()
        self.pub_episode.publish(rm.time_msg(self.t_ns))
        response.success = True
        response.message = f'reset to the initial state at t = {self.t_ns * 1e-9:.3f} s'
        self.get_logger().info(response.message)
        return response

    def publish_diagnostics(self) -> None:
        """Publish the safety counters and the fall flag on /diagnostics."""
        c = self.gate.counters
        warnings = []
        if self.physics.fallen:
            warnings.append('fallen')
        if c['fallback_steps']:
            warnings.append(f"{c['fallback_steps']} fallback steps")
        if self.stepping.waiting:
            warnings.append('waiting for a command (lockstep)')
        warnings += [f'{c[k]} commands rejected: {k}' for k in REJECT_REASONS if c[k]]
        c = {**c, **self.push_counts}
        if self.push_counts['pushes_rejected']:
            warnings.append(f"{self.push_counts['pushes_rejected']} pushes rejected")
        extra = {'fallen': str(self.physics.fallen).lower(), 'last_push': self.last_push,
                 'pushing': str(bool(self.physics.external)).lower(),
                 'sim_time_s': f'{self.t_ns * 1e-9:.3f}', 'stepping': self.p['stepping']}
        if not self.stepping.lockstep:
            extra.update({f'applied_command_age_{k}_periods': str(n)
                          for k, n in self.stepping.command_age_counts.items()})
            extra['realtime_periods_dropped'] = str(self.stepping.pacer.dropped)
        # Stamped by the node's clock like every node's diagnostics (a monitor judges them by
        # age); the sim time is the `sim_time_s` value.
        self.pub_diag.publish(rm.diagnostics_msg(self.get_clock().now().nanoseconds,
                                                 DIAGNOSTIC_NAME, c, extra, warnings,
                                                 hardware_id='biped_sim'))

    def destroy_node(self) -> None:
        """Close the physics client with the node."""
        self.physics.close()
        super().destroy_node()
