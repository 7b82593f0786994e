"""GARIC (Berenji & Khedkar, IEEE Trans. Neural Networks 3(5), 1992): AEN, ASN and SAM in numpy.

- AEN, the critic: inputs x plus a bias, sigmoid hidden layer y = sig(A x), value
  v = b . x + c . y (direct input-to-output weights plus the hidden layer).
- ASN, the actor: a fuzzy controller with triangular labels (centre, left and right spreads).
  Rule strength w_r is the softmin of its antecedent degrees, each rule's consequent is
  defuzzified by the local mean of maximum z_r = c_V + (s_VR - s_VL)(1 - w_r) / 2, and the
  action is F = sum w_r z_r / sum w_r.
- SAM: the applied action F' ~ N(F, sigma), sigma = sigma_scale exp(-r_hat); s = (F' - F) / sigma.
- Internal reinforcement r_hat = 0 at a trial's start, R - v(t, t) on failure and
  R + gamma v(t, t+1) - v(t, t) otherwise (the weights of time t on the inputs of t + 1).
- Learning: b += beta r_hat x, c += beta r_hat y, A += beta_h r_hat y (1 - y) sgn(c) x (inputs of
  time t); every ASN parameter p += eta r_hat s sign(dv/dF) dF/dp, dv/dF from the last two steps.

The ASN and its rule base: `garic/asn.py`. Pure numpy, no ROS. Rule bases and rates come from
YAML (config/garic_*.yaml).
"""

from dataclasses import dataclass
from typing import Dict, Optional, Tuple

from biped_control.garic.asn import ASN, RuleBase
import numpy as np


def sigmoid(z: np.ndarray) -> np.ndarray:
    """Return the logistic function of z."""
    return 1.0 / (1.0 + np.exp(-np.clip(z, -60.0, 60.0)))


class AEN:
    """The action evaluation network (critic)."""

    def __init__(self, n_inputs: int, n_hidden: int, rng: np.random.Generator,
                 init_scale: float = 0.1, output_init_scale: float = 0.1):
        """Random initial weights, uniform in +/- the scales (inputs include a bias).

        `init_scale` is for the hidden layer, `output_init_scale` for b and c (0 starts from a
        critic that values every state at 0, so that it cannot steer the actor before the first
        reinforcement arrives).
        """
        n = n_inputs + 1
        self.a = rng.uniform(-init_scale, init_scale, (n_hidden, n))
        self.b = rng.uniform(-output_init_scale, output_init_scale, n)
        self.c = rng.uniform(-output_init_scale, output_init_scale, n_hidden)

    @staticmethod
    def with_bias(x: np.ndarray) -> np.ndarray:
        """Return x with the bias input 1 appended."""
        return np.append(np.asarray(x, dtype=float), 1.0)

    def value(self, x: np.ndarray) -> Tuple[float, np.ndarray]:
        """Return (v, hidden activations y) for input x (without the bias)."""
        xb = self.with_bias(x)
        y = sigmoid(self.a @ xb)
        return float(self.b @ xb + self.c @ y), y

    def learn(self, r_hat: float, x: np.ndarray, y: np.ndarray, beta: float,
              beta_h: float) -> None:
        """Update with the inputs and hidden activations of time t."""
        xb = self.with_bias(x)
        self.a += beta_h * r_hat * np.outer(y * (1 - y) * np.sign(self.c), xb)
        self.b += beta * r_hat * xb
        self.c += beta * r_hat * y


class SAM:
    """The stochastic action modifier: explores around the ASN's action, the less the better.

    F' = F + sigma n, n ~ N(0, 1), with sigma = sigma_scale exp(-r_hat) (Berenji & Khedkar):
    a poor last step (r_hat < 0) widens the search. s = (F' - F) / sigma is the perturbation
    the actor's update is weighted by.
    """

    def __init__(self, sigma_scale: float, rng: np.random.Generator):
        """Keep the scale and the random stream."""
        self.sigma_scale = sigma_scale
        self.rng = rng

    def perturb(self, f: np.ndarray, r_hat: float, explore: bool
                ) -> Tuple[np.ndarray, np.ndarray]:
        """Return (F', s) for the actions `f`; without `explore`, F' = F and s = 0."""
        sigma = self.sigma_scale * float(np.exp(-r_hat))
        noise = self.rng.standard_normal(len(f)) if explore else np.zeros(len(f))
        f_applied = f + sigma * noise
        s = (f_applied - f) / sigma if sigma > 0 else np.zeros(len(f))
        return f_applied, s


ACTOR_GRADIENTS = ('garic', 'perturbation')


@dataclass(frozen=True)
class Rates:
    """Learning rates and constants of GARIC."""

    beta: float = 0.3
    beta_h: float = 0.3
    eta: float = 0.03
    eta_antecedent_factor: float = 0.01
    gamma: float = 0.9
    softmin_k: float = 10.0
    hidden: int = 5
    sigma_scale: float = 1.0
    critic_output_init: float = 0.1
    #: 'garic': p += eta r_hat s sign(dv/dF) dF/dp, sign(dv/dF) from the last two steps
    #: (Berenji & Khedkar); 'perturbation': without that factor, p += eta r_hat s dF/dp, the
    #: stochastic actor of Barto, Sutton & Anderson's ASE (a better than expected r_hat after an
    #: exploration s moves the action towards it).
    actor_gradient: str = 'garic'
    #: Control periods per learning step: the SAM's perturbation is held, and R averaged, over
    #: them (a failure ends the step, its R whole), and the AEN and ASN learn once at their end,
    #: gamma per step (1: every period, Berenji & Khedkar's).
    decision_steps: int = 1

    def __post_init__(self):
        """Reject an unknown actor gradient or a decision period below one period."""
        if self.actor_gradient not in ACTOR_GRADIENTS:
            raise ValueError(f'actor_gradient must be one of {ACTOR_GRADIENTS}, '
                             f'not {self.actor_gradient!r}')
        if int(self.decision_steps) != self.decision_steps or self.decision_steps < 1:
            raise ValueError(f'decision_steps must be a whole number >= 1, '
                             f'not {self.decision_steps!r}')


class Garic:
    """AEN + one ASN and SAM per action axis, stepped once per control period.

    One critic judges the state; each axis has its own fuzzy controller and exploration. With a
    single rule base `step` takes and returns scalars (the cart-pole), with several it takes one
    actor input per axis and returns an array. Learning can be switched off.
    """

    def __init__(self, rules, n_critic_inputs: int, rates: Rates = Rates(),
                 seed: int = 0, learning: bool = True):
        """Build the networks; `seed` draws the critic's weights and the exploration."""
        self.rates = rates
        self.rng = np.random.default_rng(seed)
        self.scalar = isinstance(rules, RuleBase)
        self.asns = [ASN(rb, rates.softmin_k) for rb in ([rules] if self.scalar else rules)]
        self.aen = AEN(n_critic_inputs, rates.hidden, self.rng,
                       output_init_scale=rates.critic_output_init)
        self.sam = SAM(rates.sigma_scale, self.rng)
        self.learning = learning
        self.explore = learning      # the SAM's perturbation; off, the ASN's action is applied
        self.start_trial()

    @property
    def asn(self) -> ASN:
        """Return the first (for the cart-pole, the only) action selection network."""
        return self.asns[0]

    def start_trial(self) -> None:
        """Forget the last step (r_hat = 0 at a trial's start)."""
        self.prev: Optional[Dict] = None
        self.r_hat = 0.0
        self.v = 0.0
        self._held = 0            # periods since the last learning step
        self._r_sum = 0.0         # their reinforcement
        self._grad_sums = None    # their dF/dp per ASN (labels, output labels), while learning
        self._grad_n = 0          # how many periods the sums hold

    def _hold(self, actors, reinforcement: float):
        """Act between two learning steps: the ASN on the state, the last perturbation held."""
        self._held += 1
        self._r_sum += reinforcement
        traces = [asn.trace(x) for asn, x in zip(self.asns, actors)]
        f = np.array([t.f for t in traces])
        if self.learning:
            if self._grad_sums is None:       # learning switched on within the span
                self._grad_sums = self._zero_sums()
            self._grad_n += 1
            for sums, asn, tr in zip(self._grad_sums, self.asns, traces):
                g_in, g_out = asn.gradients(tr)
                sums[0] += np.concatenate(g_in)
                sums[1] += g_out
        f_applied = f + self.prev['sigma'] * self.prev['s']
        return float(f_applied[0]) if self.scalar else f_applied

    def _zero_sums(self):
        """Return zero gradient sums, per ASN (input labels, output labels)."""
        return [[np.zeros_like(asn.labels), np.zeros_like(asn.out_labels)] for asn in self.asns]

    def _learn_actors(self, step: np.ndarray) -> None:
        """Move each ASN by its step times dF/dp, averaged over the periods the step held."""
        prev, rates = self.prev, self.rates
        for k, asn in enumerate(self.asns):
            if self._grad_n == 0:
                asn.learn(prev['traces'][k], step[k], rates.eta_antecedent_factor)
                continue
            g_in, g_out = asn.gradients(prev['traces'][k])
            n = self._grad_n + 1
            asn.learn_gradients((np.concatenate(g_in) + self._grad_sums[k][0]) / n,
                                (g_out + self._grad_sums[k][1]) / n, step[k],
                                rates.eta_antecedent_factor)

    def step(self, x_critic: np.ndarray, x_actor, reinforcement: float, failed: bool = False):
        """Return the applied action(s) for the current state, after learning from the last step.

        `reinforcement` is R for the transition that led to this state; `failed` marks a state
        that ends the trial (the returned action is then zero). The order, per period: the
        internal reinforcement r_hat of the last step (eq. 3); the AEN and each ASN learn from
        it with the last step's inputs and forward traces; then the AEN values the new state,
        each ASN recommends F, the SAM perturbs it, and the traces are kept for the next step.
        """
        r = self.rates
        prev = self.prev
        actors = [x_actor] if self.scalar else list(x_actor)
        if prev is not None and not failed and self._held + 1 < r.decision_steps:
            return self._hold(actors, reinforcement)
        if prev is not None and not failed:
            # R of the transitions since the last learning step, averaged over them (a
            # failure's R counts whole, wherever in the span it comes).
            reinforcement = (self._r_sum + reinforcement) / (self._held + 1)
        if prev is not None:
            v_old_new, _ = self.aen.value(x_critic)         # weights of t on inputs of t+1
            self.r_hat = (reinforcement - prev['v'] if failed
                          else reinforcement + r.gamma * v_old_new - prev['v'])
            if self.learning:
                self.aen.learn(self.r_hat, prev['x'], prev['y'], r.beta, r.beta_h)
                sign = (prev['dv_df_sign'] if r.actor_gradient == 'garic'
                        else np.ones(len(self.asns)))
                self._learn_actors(r.eta * self.r_hat * prev['s'] * sign)
        self._held, self._r_sum, self._grad_n = 0, 0.0, 0
        if failed:
            self.prev = None
            return 0.0 if self.scalar else np.zeros(len(self.asns))
        v, y = self.aen.value(x_critic)
        self.v = v
        traces = [asn.trace(x) for asn, x in zip(self.asns, actors)]
        f = np.array([t.f for t in traces])
        f_applied, s = self.sam.perturb(f, self.r_hat, self.explore)
        dv_df_sign = np.zeros(len(f))
        if prev is not None:
            df = f - prev['f']
            moved = np.abs(df) > 1e-12
            dv_df_sign[moved] = np.sign((v - prev['v']) / df[moved])
        self.prev = {'x': np.asarray(x_critic, float).copy(), 'y': y, 'v': v, 'f': f, 's': s,
                     'sigma': self.sam.sigma_scale * float(np.exp(-self.r_hat)),
                     'dv_df_sign': dv_df_sign, 'traces': traces}
        self._grad_sums = self._zero_sums() if self.learning and r.decision_steps > 1 else None
        return float(f_applied[0]) if self.scalar else f_applied
