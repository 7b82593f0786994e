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

Pure numpy, no ROS. Rule bases and rates come from YAML (config/garic_*.yaml).
"""

from dataclasses import dataclass
from typing import Dict, List, NamedTuple, Optional, Sequence, Tuple

import numpy as np

OPEN = 1e9      # the spread of an open side (a shoulder label)


def sigmoid(z: np.ndarray) -> np.ndarray:
    """Return the logistic function of z."""
    return 1.0 / (1.0 + np.exp(-np.clip(z, -60.0, 60.0)))


def triangular(x: np.ndarray, labels: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Return memberships mu (n,) of x (n,) in triangular labels (n, 3) and d mu / d(label).

    A label is (centre, left spread, right spread); a spread >= OPEN is an open side (a
    shoulder: mu = 1 beyond the centre). The gradient (n, 3) is taken on the active side and is
    zero outside the label or on a shoulder.
    """
    xs = np.asarray(x, float)
    c, left, right = np.asarray(labels, float).T
    upper = xs >= c
    spread = np.where(upper, right, left)
    dist = np.abs(xs - c)
    open_side = spread >= OPEN
    active = ~open_side & (dist < spread)
    safe = np.where(open_side, 1.0, spread)
    mu = np.where(open_side, 1.0, np.maximum(0.0, 1.0 - dist / safe))
    grad = np.zeros((len(xs), 3))
    grad[:, 0] = np.where(active, np.where(upper, 1.0, -1.0) / safe, 0.0)
    d_spread = np.where(active, dist / safe**2, 0.0)
    grad[:, 1] = np.where(upper, 0.0, d_spread)
    grad[:, 2] = np.where(upper, d_spread, 0.0)
    return mu, grad


def softmin(mu: np.ndarray, mask: np.ndarray, k: float) -> Tuple[np.ndarray, np.ndarray]:
    """Return per row w = sum mu e^{-k mu} / sum e^{-k mu} over the masked entries, and dw/dmu.

    `mu` and `mask` are (rules, antecedents); entries outside the mask do not count (their
    derivative is 0). The exponent is shifted by the row minimum: w does not change.
    """
    low = np.where(mask, mu, np.inf).min(axis=1, keepdims=True)
    e = np.where(mask, np.exp(-k * (mu - low)), 0.0)
    e_sum = e.sum(axis=1)
    w = (mu * e).sum(axis=1) / e_sum
    return w, e * (1.0 + k * (w[:, None] - mu)) / e_sum[:, None]


@dataclass
class RuleBase:
    """Fuzzy rules: labels per input, consequent labels, and rules as label indices.

    `input_labels[i]` is an (L_i, 3) array of (centre, left, right); `output_labels` an (M, 3)
    array; each rule is (antecedents, consequent) with antecedents a list of (input, label).
    """

    input_labels: List[np.ndarray]
    output_labels: np.ndarray
    rules: List[Tuple[List[Tuple[int, int]], int]]

    @classmethod
    def from_dict(cls, d: dict) -> 'RuleBase':
        """Build from the YAML layout (see config/garic_cartpole.yaml)."""
        inputs = d['inputs']
        names = [i['name'] for i in inputs]
        labels = [np.array([_spread(lab) for lab in i['labels'].values()], dtype=float)
                  for i in inputs]
        label_index = [{n: k for k, n in enumerate(i['labels'])} for i in inputs]
        out_names = list(d['outputs'])
        outputs = np.array([_spread(v) for v in d['outputs'].values()], dtype=float)
        rules = []
        for r in d['rules']:
            ante = [(names.index(inp), label_index[names.index(inp)][lab])
                    for inp, lab in r['if'].items()]
            rules.append((ante, out_names.index(r['then'])))
        return cls(labels, outputs, rules)


def _spread(v: Sequence[float]) -> Tuple[float, float, float]:
    """Read (centre, left, right) from YAML; a null spread is an open side."""
    c, left, right = v
    return (float(c), OPEN if left is None else float(left),
            OPEN if right is None else float(right))


class AsnTrace(NamedTuple):
    """One forward pass of the ASN: rule strengths and what dF/dp needs, and the action F."""

    w: np.ndarray            # rule strengths (softmin of the antecedents' memberships)
    z: np.ndarray            # each rule's defuzzified consequent
    dw_dmu: np.ndarray       # d w / d (antecedent memberships)
    dmu: np.ndarray          # d (memberships) / d (label centre, left, right)
    total: float             # sum of w
    f: float                 # the recommended action


class ASN:
    """The action selection network: a differentiable fuzzy controller (vectorised over rules).

    All antecedent labels live in one (n_labels, 3) array `labels`; `in_labels[i]` is the view of
    input i's labels. Rules are a padded table of label indices with a mask.
    """

    def __init__(self, rules: RuleBase, softmin_k: float = 10.0):
        """Copy the rule base's labels as learnable parameters."""
        self.rules = rules
        self.k = softmin_k
        sizes = [len(lab) for lab in rules.input_labels]
        self.labels = np.concatenate([np.asarray(lab, float) for lab in rules.input_labels])
        offsets = np.concatenate([[0], np.cumsum(sizes)])
        self._offsets = offsets
        self.in_labels = [self.labels[offsets[i]:offsets[i + 1]] for i in range(len(sizes))]
        self.label_input = np.repeat(np.arange(len(sizes)), sizes)
        width = max(len(ante) for ante, _ in rules.rules)
        self.ante = np.zeros((len(rules.rules), width), dtype=int)
        self.mask = np.zeros((len(rules.rules), width), dtype=bool)
        for r, (ante, _) in enumerate(rules.rules):
            self.ante[r, :len(ante)] = [offsets[i] + lab for i, lab in ante]
            self.mask[r, :len(ante)] = True
        self.consequent = np.array([out for _, out in rules.rules], dtype=int)
        self.out_labels = np.asarray(rules.output_labels, float).copy()

    def trace(self, x: np.ndarray) -> AsnTrace:
        """Return the forward pass for input x: the action F and what its gradients need."""
        mu_all, dmu = triangular(np.asarray(x, float)[self.label_input], self.labels)
        w, dw_dmu = softmin(mu_all[self.ante], self.mask, self.k)
        c, sl, sr = self.out_labels[self.consequent].T
        z = c + 0.5 * (sr - sl) * (1.0 - w)
        total = w.sum()
        f = float(w @ z / total) if total > 1e-12 else 0.0
        return AsnTrace(w, z, dw_dmu, dmu, total, f)

    def forward(self, x: np.ndarray) -> float:
        """Return the recommended action F for input x."""
        return self.trace(x).f

    def gradients(self, trace: AsnTrace) -> Tuple[List[np.ndarray], np.ndarray]:
        """Return dF/d(input labels) per input and dF/d(output labels) at a forward `trace`."""
        w, z, dw_dmu, dmu, total, f = trace
        g_labels = np.zeros_like(self.labels)
        g_out = np.zeros_like(self.out_labels)
        if total > 1e-12:
            np.add.at(g_out, self.consequent,
                      np.stack([w, -0.5 * w * (1 - w), 0.5 * w * (1 - w)], axis=1) / total)
            sl, sr = self.out_labels[self.consequent, 1], self.out_labels[self.consequent, 2]
            df_dw = (z - 0.5 * w * (sr - sl) - f) / total
            per_ante = (df_dw[:, None] * dw_dmu * self.mask)[..., None] * dmu[self.ante]
            np.add.at(g_labels, self.ante.ravel(), per_ante.reshape(-1, 3))
        o = self._offsets
        return [g_labels[o[i]:o[i + 1]] for i in range(len(self.in_labels))], g_out

    def learn(self, trace: AsnTrace, step: float, antecedent_factor: float = 1.0) -> None:
        """Move every parameter by `step` x dF/dp at `trace` (step = eta r_hat s sign(dv/dF)).

        Antecedent labels move by `antecedent_factor` x that step: their gradients are in the
        units of the inputs and are much larger than the consequents' (in those of the action).
        """
        g_in, g_out = self.gradients(trace)
        self.labels += antecedent_factor * step * np.concatenate(g_in)
        np.maximum(self.labels[:, 1:], 1e-3, out=self.labels[:, 1:])     # spreads stay positive
        self.out_labels += step * g_out
        np.maximum(self.out_labels[:, 1:], 1e-3, out=self.out_labels[:, 1:])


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

    def __post_init__(self):
        """Reject an unknown actor gradient."""
        if self.actor_gradient not in ACTOR_GRADIENTS:
            raise ValueError(f'actor_gradient must be one of {ACTOR_GRADIENTS}, '
                             f'not {self.actor_gradient!r}')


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
        if prev is not None:
            v_old_new, _ = self.aen.value(x_critic)         # weights of t on inputs of t+1
            self.r_hat = (reinforcement - prev['v'] if failed
                          else reinforcement + r.gamma * v_old_new - prev['v'])
            if self.learning:
                self.aen.learn(self.r_hat, prev['x'], prev['y'], r.beta, r.beta_h)
                for k, asn in enumerate(self.asns):
                    sign = (prev['dv_df_sign'][k] if r.actor_gradient == 'garic' else 1.0)
                    asn.learn(prev['traces'][k], r.eta * self.r_hat * prev['s'][k] * sign,
                              r.eta_antecedent_factor)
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
                     'dv_df_sign': dv_df_sign, 'traces': traces}
        return float(f_applied[0]) if self.scalar else f_applied
