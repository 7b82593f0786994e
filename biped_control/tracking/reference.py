"""The nominal at one instant, as the tracking law reads it (`reference_at`)."""

from dataclasses import dataclass

from biped_control.gait.nominal import NominalGait
from biped_sim.model import description as desc
import numpy as np


@dataclass
class Reference:
    """The nominal at one instant."""

    index: int
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    stance_code: int
    left_share: float
    zmp_nominal_m: np.ndarray


def reference_at(gait: NominalGait, t_s: float) -> Reference:
    """Return the nominal sample at time `t_s` (held at rest after the gait's end)."""
    dt = gait.t[1] - gait.t[0]
    # Plain ints: np.clip on a scalar costs more than the rest of this function.
    k = min(max(round((t_s - gait.t[0]) / dt), 0), gait.t.size - 1)
    after_end = t_s > gait.t[-1] + 1e-9
    zero = np.zeros(desc.NUM_JOINTS)
    return Reference(k, gait.q[k], zero if after_end else gait.qd[k],
                     zero if after_end else gait.qdd[k], int(gait.stance[k]),
                     float(gait.left_load_fraction[k]), gait.zmp_nominal[k])
