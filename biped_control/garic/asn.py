"""GARIC's action selection network (ASN): a differentiable fuzzy controller, and its rule base.

Triangular labels (centre, left and right spreads); a rule's strength w_r is the softmin of its
antecedent degrees, its consequent is defuzzified by the local mean of maximum
z_r = c_V + (s_VR - s_VL)(1 - w_r) / 2, and the action is F = sum w_r z_r / sum w_r
(Berenji & Khedkar 1992). Every label is a learnable parameter: `ASN.gradients` gives dF/dp.
Pure numpy; rule bases come from YAML (config/garic_*.yaml).
"""

from dataclasses import dataclass
from typing import List, NamedTuple, Sequence, Tuple

import numpy as np

OPEN = 1e9      # the spread of an open side (a shoulder label)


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
        self.learn_gradients(np.concatenate(g_in), g_out, step, antecedent_factor)

    def learn_gradients(self, g_labels: np.ndarray, g_out: np.ndarray, step: float,
                        antecedent_factor: float = 1.0) -> None:
        """Move the labels by `step` x given gradients (flat input labels, output labels)."""
        self.labels += antecedent_factor * step * g_labels
        np.maximum(self.labels[:, 1:], 1e-3, out=self.labels[:, 1:])     # spreads stay positive
        self.out_labels += step * g_out
        np.maximum(self.out_labels[:, 1:], 1e-3, out=self.out_labels[:, 1:])
