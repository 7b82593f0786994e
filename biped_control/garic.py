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
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

OPEN = 1e9      # the spread of an open side (a shoulder label)


def sigmoid(z: np.ndarray) -> np.ndarray:
    """Return the logistic function of z."""
    return 1.0 / (1.0 + np.exp(-np.clip(z, -60.0, 60.0)))


def triangular(x: float, centre: float, left: float, right: float) -> float:
    """Return the membership of x in a triangular label (spreads >= OPEN make a shoulder)."""
    if x >= centre:
        return 1.0 if right >= OPEN else max(0.0, 1.0 - (x - centre) / right)
    return 1.0 if left >= OPEN else max(0.0, 1.0 - (centre - x) / left)


def triangular_grad(x: float, centre: float, left: float, right: float) -> np.ndarray:
    """Return d mu / d (centre, left, right) on the active side (zero outside or on a shoulder)."""
    if x >= centre:
        if right >= OPEN or x - centre >= right:
            return np.zeros(3)
        return np.array([1.0 / right, 0.0, (x - centre) / right**2])
    if left >= OPEN or centre - x >= left:
        return np.zeros(3)
    return np.array([-1.0 / left, (centre - x) / left**2, 0.0])


def softmin(mu: np.ndarray, k: float) -> Tuple[float, np.ndarray]:
    """Return (w, dw/dmu) of the softmin w = sum mu e^{-k mu} / sum e^{-k mu}."""
    e = np.exp(-k * (mu - mu.min()))          # shifted for stability; w is shift-invariant
    w = float(mu @ e / e.sum())
    return w, e * (1.0 + k * (w - mu)) / e.sum()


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


class ASN:
    """The action selection network: a differentiable fuzzy controller."""

    def __init__(self, rules: RuleBase, softmin_k: float = 10.0):
        """Copy the rule base's labels as learnable parameters."""
        self.rules = rules
        self.k = softmin_k
        self.in_labels = [lab.copy() for lab in rules.input_labels]
        self.out_labels = rules.output_labels.copy()
        self._cache = None

    def forward(self, x: np.ndarray) -> float:
        """Return the recommended action F for input x (and keep what the gradient needs)."""
        ws, zs, dws = [], [], []
        for ante, out in self.rules.rules:
            mu = np.array([triangular(x[i], *self.in_labels[i][lab]) for i, lab in ante])
            w, dw = softmin(mu, self.k)
            c, sl, sr = self.out_labels[out]
            ws.append(w)
            zs.append(c + 0.5 * (sr - sl) * (1.0 - w))
            dws.append(dw)
        ws, zs = np.array(ws), np.array(zs)
        total = ws.sum()
        f = float(ws @ zs / total) if total > 1e-12 else 0.0
        self._cache = (np.asarray(x, dtype=float).copy(), ws, zs, dws, total, f)
        return f

    def gradients(self) -> Tuple[List[np.ndarray], np.ndarray]:
        """Return dF/d(input labels) and dF/d(output labels) at the last `forward`."""
        x, ws, zs, dws, total, f = self._cache
        g_in = [np.zeros_like(lab) for lab in self.in_labels]
        g_out = np.zeros_like(self.out_labels)
        if total <= 1e-12:
            return g_in, g_out
        for r, (ante, out) in enumerate(self.rules.rules):
            c, sl, sr = self.out_labels[out]
            w = ws[r]
            g_out[out] += np.array([w, -0.5 * w * (1 - w), 0.5 * w * (1 - w)]) / total
            df_dw = (zs[r] + w * (-0.5 * (sr - sl)) - f) / total
            for (i, lab), dw_dmu in zip(ante, dws[r]):
                g_in[i][lab] += df_dw * dw_dmu * triangular_grad(x[i], *self.in_labels[i][lab])
        return g_in, g_out

    def learn(self, step: float, antecedent_factor: float = 1.0) -> None:
        """Move every parameter by `step` x dF/dp (step = eta r_hat s sign(dv/dF)).

        Antecedent labels move by `antecedent_factor` x that step: their gradients are in the
        units of the inputs and are much larger than the consequents' (in those of the action).
        """
        g_in, g_out = self.gradients()
        for lab, g in zip(self.in_labels, g_in):
            lab += antecedent_factor * step * g
            np.maximum(lab[:, 1:], 1e-3, out=lab[:, 1:])     # spreads stay positive
        self.out_labels += step * g_out
        np.maximum(self.out_labels[:, 1:], 1e-3, out=self.out_labels[:, 1:])


class AEN:
    """The action evaluation network (critic)."""

    def __init__(self, n_inputs: int, n_hidden: int, rng: np.random.Generator,
                 init_scale: float = 0.1):
        """Random initial weights, uniform in +/- init_scale (inputs include a bias)."""
        n = n_inputs + 1
        self.a = rng.uniform(-init_scale, init_scale, (n_hidden, n))
        self.b = rng.uniform(-init_scale, init_scale, n)
        self.c = rng.uniform(-init_scale, init_scale, n_hidden)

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


class Garic:
    """AEN + ASN + SAM, stepped once per control period; learning can be switched off."""

    def __init__(self, rules: RuleBase, n_critic_inputs: int, rates: Rates = Rates(),
                 seed: int = 0, learning: bool = True):
        """Build the networks; `seed` draws the critic's weights and the exploration."""
        self.rates = rates
        self.rng = np.random.default_rng(seed)
        self.asn = ASN(rules, rates.softmin_k)
        self.aen = AEN(n_critic_inputs, rates.hidden, self.rng)
        self.learning = learning
        self.start_trial()

    def start_trial(self) -> None:
        """Forget the last step (r_hat = 0 at a trial's start)."""
        self.prev: Optional[Dict] = None
        self.r_hat = 0.0

    def step(self, x_critic: np.ndarray, x_actor: np.ndarray, reinforcement: float,
             failed: bool = False) -> float:
        """Return the action for the current state, after learning from the last transition.

        `reinforcement` is R for the transition that led to this state; `failed` marks a state
        that ends the trial (the returned action is then irrelevant).
        """
        r = self.rates
        prev = self.prev
        if prev is not None:
            v_old_new, _ = self.aen.value(x_critic)         # weights of t on inputs of t+1
            self.r_hat = (reinforcement - prev['v'] if failed
                          else reinforcement + r.gamma * v_old_new - prev['v'])
            if self.learning:
                self.aen.learn(self.r_hat, prev['x'], prev['y'], r.beta, r.beta_h)
                self.asn._cache = prev['asn_cache']
                self.asn.learn(r.eta * self.r_hat * prev['s'] * prev['dv_df_sign'],
                               r.eta_antecedent_factor)
        if failed:
            self.prev = None
            return 0.0
        v, y = self.aen.value(x_critic)
        f = self.asn.forward(x_actor)
        sigma = r.sigma_scale * float(np.exp(-self.r_hat))
        f_applied = f + sigma * float(self.rng.standard_normal())
        s = (f_applied - f) / sigma if sigma > 0 else 0.0
        dv_df_sign = 0.0
        if prev is not None and abs(f - prev['f']) > 1e-12:
            dv_df_sign = float(np.sign((v - prev['v']) / (f - prev['f'])))
        self.prev = {'x': np.asarray(x_critic, float).copy(), 'y': y, 'v': v, 'f': f, 's': s,
                     'dv_df_sign': dv_df_sign, 'asn_cache': self.asn._cache}
        return f_applied
