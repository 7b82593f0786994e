"""Open-loop playback of a nominal gait in PyBullet with Bullet's own joint position servo.

A check of the nominal that involves none of the project's controllers: the joints are driven
along q0(t), q0_dot(t) by Bullet's POSITION_CONTROL motors (torques capped at the URDF limits) and
the base is free. It reports how far the robot walks and how the ZMP measured from the sole
wrenches compares with the nominal (full-model) ZMP, over the whole walk and separately in single
and double support.

Bullet's motors are constraints solved together with the contacts; with the default 50 solver
iterations the stiff servos of 18 joints do not converge and the robot falls after 5 steps, so
the check runs the solver with `PLAYBACK_SOLVER_ITERATIONS`. With rigid contacts, double
support under stiff servos is a statically indeterminate closed chain (the robot rocks from the
rear heel to the front toe), so by default the check gives the soles the compliance of a rubber
sole (`PLAYBACK_SOLE`: per contact point, four per sole, about 12 MN/m per foot). The servo
gets the nominal at every physics step (interpolated between the control-period samples).
Sweep and reasoning: bench/RESULTS.md.
"""

import dataclasses
from dataclasses import dataclass
from typing import Optional

from biped_control.dynamics.measured_zmp import zmp_xy_or_nan, ZmpEstimator
from biped_control.gait.nominal import NominalGait
from biped_sim.physics.plant import BipedPhysics, InitialState
from biped_sim.physics.sim_config import SimConfig
import numpy as np

PLAYBACK_SERVO_GAIN = 0.05          # Bullet's positionGain, per physics step
PLAYBACK_SOLVER_ITERATIONS = 500
PLAYBACK_SOLE = {'sole_stiffness_n_m': 3e6, 'sole_damping_n_s_m': 3e4}


def playback_config(**overrides) -> SimConfig:
    """Return the simulation settings of the check (flat ground), with `overrides`."""
    return SimConfig(**{'solver_iterations': PLAYBACK_SOLVER_ITERATIONS, **PLAYBACK_SOLE,
                        **overrides})


@dataclass
class PlaybackResult:
    """Outcome of a playback: fall time (None if it did not fall), distance, ZMP errors.

    The RMS errors are the norm of the world x/y error; `zmp_measured` is NaN where no sole
    carried load.
    """

    fell_at_s: Optional[float]
    steps_completed: int
    distance_m: float
    rms_zmp_error_m: float
    rms_zmp_error_single_support_m: float
    rms_zmp_error_double_support_m: float
    zmp_measured: np.ndarray


def play_back(gait: NominalGait, position_gain: float = PLAYBACK_SERVO_GAIN,
              velocity_gain: float = 1.0,
              config: Optional[SimConfig] = None, interpolate: bool = True) -> PlaybackResult:
    """Drive a fresh simulation along `gait` with Bullet's position servo; see the module doc.

    With `interpolate` the servo gets its reference at every physics step, the nominal (sampled
    at the control period) interpolated linearly; without, each sample is held for a control
    period (2 ms, i.e. two physics steps with the reference of the period's end).
    """
    config = config or playback_config()
    if interpolate:
        config = dataclasses.replace(config, control_period_s=config.physics_dt_s)
    period = config.substeps * config.physics_dt_s
    t = np.arange(1, int(round(gait.t[-1] / period)) + 1) * period
    q_ref, qd_ref, zmp_ref = (_sample(gait.t, a, t) for a in (gait.q, gait.qd, gait.zmp_nominal))
    stance = gait.stance[np.clip(np.searchsorted(gait.t, t - 1e-9), 0, gait.t.size - 1)]
    sim = BipedPhysics(config)
    try:
        sim.reset(InitialState(q_rad=gait.q[0], qd_rad_s=gait.qd[0], anchor='mid'), t_s=0.0)
        zmp, fell, estimator = [], None, ZmpEstimator()
        start = sim.state().base_position_world_m.copy()
        for k in range(t.size):
            sim.servo(q_ref[k], qd_ref[k], position_gain, velocity_gain)
            state = sim.state()
            zmp.append(zmp_xy_or_nan(estimator.estimate_state(state)))
            if state.fallen:
                fell = float(t[k])
                break
        zmp = np.array(zmp)
        n = len(zmp)
        err = zmp - zmp_ref[:n]
        double = stance[:n] == 0
        touchdowns = np.flatnonzero((gait.stance[1:] == 0) & (gait.stance[:-1] != 0)) + 1
        done = int(np.sum(gait.t[touchdowns] <= t[n - 1] + 1e-9))
        return PlaybackResult(fell, done, float(state.base_position_world_m[0] - start[0]),
                              _rms_norm(err), _rms_norm(err[~double]), _rms_norm(err[double]),
                              zmp)
    finally:
        sim.close()


def _sample(t_samples_s: np.ndarray, values: np.ndarray, t_s: np.ndarray) -> np.ndarray:
    """Return the rows of `values` (one per sample time) linearly interpolated at `t_s`."""
    return np.stack([np.interp(t_s, t_samples_s, col) for col in values.T], axis=1)


def _rms_norm(err_m: np.ndarray) -> float:
    """Return the RMS of the row norms of (n, 2) errors, ignoring NaN rows (NaN if none)."""
    sq = np.sum(err_m**2, axis=1)
    sq = sq[np.isfinite(sq)]
    return float(np.sqrt(np.mean(sq))) if sq.size else float('nan')
