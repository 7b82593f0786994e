"""How much command latency the tracking loop tolerates: the 10-step walk with delayed torques.

    .venv/bin/python bench/command_delay.py

In-process trial loop (no ROS, flat ground, P1 alone). The torque applied in each control period
is the one computed `d` periods earlier, for a constant d, or d drawn per period from the ages
that realtime stepping measured as separate processes (bench_graph.py, events executor). Prints
whether the robot fell, how far it walked and the RMS ZMP error, with the tracking's gains as
they are and with a lower natural frequency in double support.
"""

import collections
from typing import Optional, Sequence

from biped_control.gait import scenarios
from biped_control.study.trials import run_trial
from biped_control.tracking.gains import TrackingGains
import numpy as np

# Shares of commands applied 0, 1 and 2 periods old, bench_graph.py realtime/events (session 4).
MEASURED_AGE_SHARES = (0.11, 0.61, 0.28)


def delayed_walk(delay: Optional[int], shares: Sequence[float] = MEASURED_AGE_SHARES,
                 seed: int = 0, double_support_wn: Optional[float] = None) -> str:
    """Walk with torques `delay` periods old (None: ages drawn from `shares`); one result line.

    `double_support_wn` [rad/s]: the tracking's natural frequency in double support (None: the
    single-support 20 rad/s).
    """
    rng = np.random.default_rng(seed)
    history = collections.deque(maxlen=max(delay or 0, len(shares) - 1) + 1)

    def delay_torque(t, state, out):
        history.appendleft(out.tau_nm.copy())
        d = delay if delay is not None else int(rng.choice(len(shares), p=shares))
        return history[min(d, len(history) - 1)] - out.tau_nm

    gains = TrackingGains(double_support_natural_frequency_rad_s=double_support_wn)
    log = run_trial(scenarios.build('walk', steps=10), extra_torque=delay_torque, gains=gains)
    zmp_rms_cm = 100 * np.sqrt(np.nanmean(np.sum(log.zmp_error_m ** 2, axis=1)))
    what = (f'{delay} periods' if delay is not None
            else 'ages drawn from ' + '/'.join(f'{s:.2f}' for s in shares))
    fell = f'fell at {log.fell_at_s:.2f} s' if log.fell_at_s is not None else 'walked'
    ds = f'{double_support_wn:g}' if double_support_wn is not None else 'as single support'
    return (f'command delay {what}, double-support wn {ds}: {fell}, '
            f'x = {log.base_position_m[-1, 0]:.2f} m, ZMP RMS {zmp_rms_cm:.1f} cm')


def main() -> None:
    """Print one line per delay."""
    for ds_wn in (None, 10.0):
        for delay in (0, 1, 2, 3, 5, None):
            print(delayed_walk(delay, double_support_wn=ds_wn), flush=True)


if __name__ == '__main__':
    main()
