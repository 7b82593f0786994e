"""ZMP preview control on the cart-table model (Kajita et al., ICRA 2003).

The CoM moves at constant height z_c; per horizontal axis the state is x = (c, c', c''), the
input is the jerk, and the cart-table ZMP is p = c - (z_c / g) c''. An optimal servo with
integral action (Katayama et al. 1985, as used by Kajita 2003) tracks a ZMP reference known
`horizon` ahead; in its incremental form, with e = p - p_ref,

    du_k = -G_i e_k - G_x (x_k - x_{k-1}) - sum_{l=1..N} G_p(l) (p_ref_{k+l} - p_ref_{k+l-1})

Reproductions of Kajita 2003 use T = 5 ms, z_c = 0.814 m, Q_e = 1, Q_x = 0, R = 1e-6, N = 1.6 s.
"""

from dataclasses import dataclass
from typing import Tuple

import numpy as np
from scipy.linalg import solve_discrete_are

GRAVITY_M_S2 = 9.81


@dataclass(frozen=True)
class PreviewGains:
    """Gains of the preview servo for one sampling period and CoM height."""

    dt_s: float
    com_height_m: float
    a: np.ndarray          # (3, 3) cart-table state transition
    b: np.ndarray          # (3,) jerk input
    c: np.ndarray          # (3,) ZMP output
    g_i: float             # integral gain
    g_x: np.ndarray        # (3,) state gain
    g_p: np.ndarray        # (N,) preview gains, l = 1..N


def cart_table(dt_s: float, com_height_m: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (A, B, C) of the discrete cart-table model with jerk input."""
    a = np.array([[1.0, dt_s, dt_s**2 / 2], [0.0, 1.0, dt_s], [0.0, 0.0, 1.0]])
    b = np.array([dt_s**3 / 6, dt_s**2 / 2, dt_s])
    c = np.array([1.0, 0.0, -com_height_m / GRAVITY_M_S2])
    return a, b, c


def preview_gains(dt_s: float, com_height_m: float, horizon_s: float = 1.6,
                  q_e: float = 1.0, r: float = 1e-6) -> PreviewGains:
    """Solve the Riccati equation of the augmented (integral) system and the preview gains."""
    a, b, c = cart_table(dt_s, com_height_m)
    # Augmented state (e_k, dx_k): e the ZMP error, dx the state increment.
    a_aug = np.zeros((4, 4))
    a_aug[0, 0] = 1.0
    a_aug[0, 1:] = c @ a
    a_aug[1:, 1:] = a
    b_aug = np.concatenate([[c @ b], b]).reshape(4, 1)
    q_aug = np.zeros((4, 4))
    q_aug[0, 0] = q_e
    p = solve_discrete_are(a_aug, b_aug, q_aug, np.array([[r]]))
    denom = r + float((b_aug.T @ p @ b_aug)[0, 0])
    k = (b_aug.T @ p @ a_aug).ravel() / denom
    g_i, g_x = k[0], k[1:]
    n = int(round(horizon_s / dt_s))
    a_cl = a_aug - b_aug @ k.reshape(1, 4)
    i_vec = np.array([1.0, 0.0, 0.0, 0.0])
    x_vec = -a_cl.T @ p @ i_vec
    g_p = np.empty(n)
    g_p[0] = -g_i
    for l_idx in range(1, n):
        g_p[l_idx] = float(b_aug.ravel() @ x_vec) / denom
        x_vec = a_cl.T @ x_vec
    return PreviewGains(dt_s, com_height_m, a, b, c, g_i, g_x, g_p)


def track_zmp(gains: PreviewGains, zmp_ref_m: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """Run the preview servo along a ZMP reference; return the CoM states (K, 3).

    The incremental form is used (the optimal servo's own variables: the jerk increment acts on
    the ZMP error, the state increment and the previewed reference increments). Started from
    rest with zero jerk, it eases into motion instead of the jerk spike the absolute form gives
    when the reference moves within the first preview horizon.

    Args:
        gains: from `preview_gains`.
        zmp_ref_m: (K,) reference of one horizontal axis [m]; it is held at its last value beyond
            its end, so the reference should end at rest.
        x0: initial (c, c', c'') of that axis.

    Returns:
        (K, 3) array of (c, c', c'') at each sample, the first being x0.
    """
    ref = np.asarray(zmp_ref_m, dtype=float)
    n_prev = gains.g_p.size
    padded = np.concatenate([ref, np.full(n_prev + 1, ref[-1])])
    d_ref = np.diff(padded)                 # d_ref[j] = ref[j + 1] - ref[j]
    x = np.asarray(x0, dtype=float).copy()
    dx = np.zeros(3)
    u = 0.0
    out = np.empty((ref.size, 3))
    for k in range(ref.size):
        out[k] = x
        e = gains.c @ x - ref[k]
        u += -gains.g_i * e - gains.g_x @ dx - gains.g_p @ d_ref[k:k + n_prev]
        x_next = gains.a @ x + gains.b * u
        dx, x = x_next - x, x_next
    return out
