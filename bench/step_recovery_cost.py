"""What balance recovery by stepping costs the tracking law per control period.

    .venv/bin/python bench/step_recovery_cost.py [--repeat 200]

On the flat 5-step walk's nominal, in mid single support of step 3 with a lateral CoM velocity
error of 0.25 m/s: the decision (capture point, the preview-servo plan and its IK reach check
every 50 ms), the reference while the shift is under way (one whole-body IK solve with its
velocity and acceleration per period), and the observation of an unpushed state (the CoM and its
rate from the measured state, every period once `recovery: stepping` is on).
"""

import argparse
import time

from biped_control.gait import footsteps as fs
from biped_control.gait import scenarios
from biped_control.gait.step_recovery import StepRecovery
import numpy as np
import pinocchio as pin


def nominal_state(gait, k, base_velocity_world=(0.0, 0.0, 0.0)):
    """Return Pinocchio (q, v) of the nominal at sample k, the base moving as given plus."""
    q = np.concatenate([gait.base_pose[k], gait.q[k]])
    rot = pin.Quaternion(gait.base_pose[k][3:]).toRotationMatrix()
    lin = gait.base_twist[k][:3] + np.asarray(base_velocity_world)
    return q, np.concatenate([rot.T @ lin, rot.T @ gait.base_twist[k][3:], gait.qd[k]])


def main() -> None:
    """Print the three costs."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--repeat', type=int, default=200)
    n = ap.parse_args().repeat
    gait = scenarios.build('walk', steps=5).gait
    st = fs.plan_steps(fs.GaitParams(**gait.params))[2]
    k = int(round(0.5 * (st.liftoff_s + st.touchdown_s) / (gait.t[1] - gait.t[0])))
    stance = fs.OTHER[st.side]
    side = -1.0 if stance == 'left' else 1.0
    decisions, references, observations = [], [], []
    for _ in range(5):
        rec = StepRecovery(gait)
        q, v = nominal_state(gait, k, (0.0, 0.25 * side, 0.0))
        t0 = time.perf_counter()
        assert rec.update(float(gait.t[k]), q, v, stance) is not None
        decisions.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        for i in range(n):
            rec.reference(k + i)
        references.append((time.perf_counter() - t0) / n)
        fresh = StepRecovery(gait)
        q, v = nominal_state(gait, k)
        t0 = time.perf_counter()
        for i in range(n):
            fresh.update(float(gait.t[k + i]), q, v, stance)
        observations.append((time.perf_counter() - t0) / n)
    print(f'decision (plan and reach check): {min(decisions) * 1e3:.1f} ms (best of 5); '
          f'reference per period while shifting: {min(references) * 1e3:.2f} ms; '
          f'observation per period: {min(observations) * 1e3:.3f} ms')


if __name__ == '__main__':
    main()
