"""Locally weighted projection regression (LWPR), float model: the balance learner's map.

Paper 002 learns its balance function B_p with LWPR (Vijayakumar, D'Souza and Schaal,
"Incremental online learning in high dimensions", Neural Computation 17(12), 2005).  This
is our own implementation from that paper, in float64, and the reference for the bit-true
model and the core that come after it.  What it computes:

* **Receptive fields.**  Field k has a centre ``c_k`` and a diagonal distance metric
  ``D_k``; its activation for an input ``x`` is the Gaussian kernel
  ``w_k = exp(-1/2 sum_j D_kj (x_j - c_kj)^2)``, over the input scaled by ``norm_in``.
* **Local regression**, per field: incremental partial least squares (the paper's
  Table 3).  With forgetting factor ``lam``::

      W  <- lam W + w;   x0 <- (lam W_old x0 + w x) / W;   b0 <- (lam W_old b0 + w y) / W
      z = x - x0;   res = y - b0
      for each projection r:
          u_r  <- lam u_r  + w z res          (projection direction)
          s    =  z . u_r / |u_r|             (0 while u_r = 0)
          SS_r <- lam SS_r + w s^2
          SR_r <- lam SR_r + w s res
          SZ_r <- lam SZ_r + w z s
          beta_r = SR_r / SS_r;   p_r = SZ_r / SS_r
          z <- z - s p_r;         res <- res - s beta_r

  and its prediction ``y_k = b0 + sum_r beta_r s_r`` with the same projections of
  ``x - x0``.
* **Prediction**: the activation-weighted mean ``sum w_k y_k / sum w_k`` over the fields
  with ``w_k > w_cutoff``; 0 where no field is active (the balance function starts at zero
  output, paper 002).
* **Update** with ``(x, y)``: every field with ``w_k > w_cutoff`` learns; if none has
  ``w_k > w_gen``, a new field is centred on ``x`` with ``D = init_d`` (and learns ``y``
  there: its ``b0`` becomes ``y``).  Each field's forgetting factor moves from
  ``init_lambda`` towards ``final_lambda``: ``lam <- tau lam + (1 - tau) final_lambda`` at
  each of its updates.

Our reading, where paper 002 and the 2005 paper leave room (docs/balance.md):

* The number of projections is the input dimension from the start (``n_in``, 2 or 3): with
  so few inputs partial least squares with every projection spans the input space, there is
  nothing to prune, and the hardware's datapath has one fixed shape.  The 2005 paper adds
  projections as they reduce the error; with all of them present that test never matters.
* The distance metric is not adapted (no gradient descent on the leave-one-out cost):
  paper 002 says only that it uses "a relatively large kernel size", a fixed kernel is what
  a 12 ms hardware budget affords, and every field keeps ``init_d``.
* A fixed maximum number of fields (``max_fields``, the core's memory): once all are in
  use no field is created; ``refused`` counts the inputs that would have made one.
* Defaults are the original library's (a source of facts only): ``init_d`` 25,
  ``w_gen`` 0.1, forgetting 0.999 -> 0.99999 with ``tau`` 0.9999, a field updated when
  ``w > 0.001``; ``init_ss`` (1e-10) starts each ``SS_r`` so that no division is by zero.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field

import numpy as np

from gaitcore.golden.checks import check_range

__all__ = ["LwprConfig", "ReceptiveField", "Lwpr"]


@dataclass(frozen=True)
class LwprConfig:
    """LWPR settings.

    Parameters
    ----------
    n_in : int
        Input dimension, 1..8.
    max_fields : int
        Most receptive fields the model holds, >= 1.
    init_d : float or sequence of float
        Diagonal of a new field's distance metric, in the units of the scaled input
        (``x / norm_in``), each > 0.  A larger value is a narrower kernel: a field's
        activation falls to ``w_gen`` at ``sqrt(2 ln(1 / w_gen) / init_d)`` from its centre.
    norm_in : sequence of float
        Input scales (the input is divided by them), each > 0; default all 1.
    w_gen : float
        A new field is made when no field is activated above this, in (0, 1).
    w_cutoff : float
        A field with activation at or below this neither learns nor predicts, in (0, w_gen).
    init_lambda, final_lambda : float
        Forgetting factor of a new field and its limit, in (0, 1].
    tau_lambda : float
        Rate at which the forgetting factor moves to its limit, in (0, 1].
    init_ss : float
        Initial ``SS_r`` of every projection, > 0.
    """
    n_in: int = 2
    max_fields: int = 32
    init_d: float | tuple[float, ...] = 25.0
    norm_in: tuple[float, ...] | None = None
    w_gen: float = 0.1
    w_cutoff: float = 0.001
    init_lambda: float = 0.999
    final_lambda: float = 0.99999
    tau_lambda: float = 0.9999
    init_ss: float = 1e-10

    def __post_init__(self):
        n = operator.index(self.n_in)
        if not 1 <= n <= 8:
            raise ValueError(f"n_in must be in 1..8, got {self.n_in}")
        if operator.index(self.max_fields) < 1:
            raise ValueError(f"max_fields must be >= 1, got {self.max_fields}")
        d = np.broadcast_to(np.asarray(self.init_d, float), (n,)) \
            if np.ndim(self.init_d) == 0 else np.asarray(self.init_d, float)
        if d.shape != (n,):
            raise ValueError(f"init_d must be one number or {n} numbers, got {self.init_d}")
        for j, v in enumerate(d):
            check_range(f"init_d[{j}]", v, 0.0, math.inf, lo_open=True)
        norm = np.ones(n) if self.norm_in is None else np.asarray(self.norm_in, float)
        if norm.shape != (n,):
            raise ValueError(f"norm_in must have {n} numbers, got {self.norm_in}")
        for j, v in enumerate(norm):
            check_range(f"norm_in[{j}]", v, 0.0, math.inf, lo_open=True)
        check_range("w_gen", self.w_gen, 0.0, 1.0, lo_open=True, hi_open=True)
        if not (0 < float(self.w_cutoff) < float(self.w_gen)):
            raise ValueError(f"w_cutoff must be in (0, w_gen = {self.w_gen}), "
                             f"got {self.w_cutoff}")
        for name in ("init_lambda", "final_lambda", "tau_lambda"):
            check_range(name, getattr(self, name), 0.0, 1.0, lo_open=True)
        check_range("init_ss", self.init_ss, 0.0, math.inf, lo_open=True)
        object.__setattr__(self, "init_d", tuple(float(v) for v in d))
        object.__setattr__(self, "norm_in", tuple(float(v) for v in norm))

    @property
    def n_proj(self) -> int:
        """Projections per field: the input dimension (module docstring)."""
        return self.n_in

    @property
    def generation_radius(self) -> np.ndarray:
        """Per input, in the input's own units: how far from a field's centre (along that
        input alone) its activation falls to ``w_gen``."""
        d = np.asarray(self.init_d)
        return np.sqrt(2 * math.log(1 / self.w_gen) / d) * np.asarray(self.norm_in)


@dataclass
class ReceptiveField:
    """One local linear model (float64 arrays; ``n`` inputs, ``n`` projections)."""
    c: np.ndarray          # centre (scaled input)
    d: np.ndarray          # diagonal distance metric
    lam: float             # forgetting factor
    W: float = 0.0         # sum of (forgotten) activations
    x0: np.ndarray = field(default=None)
    b0: float = 0.0
    u: np.ndarray = field(default=None)    # (n_proj, n) projection directions
    ss: np.ndarray = field(default=None)   # (n_proj,)
    sr: np.ndarray = field(default=None)   # (n_proj,)
    sz: np.ndarray = field(default=None)   # (n_proj, n)
    n_data: int = 0

    @classmethod
    def new(cls, cfg: LwprConfig, c: np.ndarray) -> ReceptiveField:
        n, r = cfg.n_in, cfg.n_proj
        return cls(c=c.copy(), d=np.asarray(cfg.init_d, float), lam=cfg.init_lambda,
                   x0=c.copy(), u=np.zeros((r, n)), ss=np.full(r, cfg.init_ss),
                   sr=np.zeros(r), sz=np.zeros((r, n)))

    def _projections(self, z: np.ndarray):
        """Yield (r, s_r, z before r) along the projections of the centred input ``z``."""
        z = z.copy()
        for r in range(len(self.ss)):
            norm = float(np.linalg.norm(self.u[r]))
            s = float(np.dot(z, self.u[r])) / norm if norm > 0 else 0.0
            yield r, s, z
            z = z - s * self.sz[r] / self.ss[r]

    def predict(self, xs: np.ndarray) -> float:
        y = self.b0
        for r, s, _ in self._projections(xs - self.x0):
            y += s * self.sr[r] / self.ss[r]
        return y

    def update(self, cfg: LwprConfig, xs: np.ndarray, y: float, w: float) -> None:
        lam = self.lam
        self.W = lam * self.W + w
        # The means as moving averages: equal to (lam W_old m + w new) / W, and a sample
        # equal to the mean leaves it exactly (a step's equal targets give res = 0, not
        # rounding noise that would set u's direction).
        a = w / self.W
        self.x0 = self.x0 + a * (xs - self.x0)
        self.b0 = self.b0 + a * (y - self.b0)
        z = xs - self.x0
        res = y - self.b0
        for r in range(len(self.ss)):
            self.u[r] = lam * self.u[r] + w * z * res
            norm = float(np.linalg.norm(self.u[r]))
            s = float(np.dot(z, self.u[r])) / norm if norm > 0 else 0.0
            self.ss[r] = lam * self.ss[r] + w * s * s
            self.sr[r] = lam * self.sr[r] + w * s * res
            self.sz[r] = lam * self.sz[r] + w * z * s
            z = z - s * self.sz[r] / self.ss[r]
            res = res - s * self.sr[r] / self.ss[r]
        self.lam = cfg.tau_lambda * lam + (1 - cfg.tau_lambda) * cfg.final_lambda
        self.n_data += 1


class Lwpr:
    """An LWPR model with one output (module docstring).

    Parameters
    ----------
    config : LwprConfig

    Attributes
    ----------
    fields : list of ReceptiveField
        In order of creation.
    refused : int
        Inputs that would have created a field while ``max_fields`` were in use.
    """

    def __init__(self, config: LwprConfig = LwprConfig()):
        self.config = config
        self.fields: list[ReceptiveField] = []
        self.refused = 0
        self._norm = np.asarray(config.norm_in)
        self._c = np.empty((0, config.n_in))   # every field's centre and metric, stacked
        self._d = np.empty((0, config.n_in))

    def _scaled(self, x) -> np.ndarray:
        xs = np.asarray(x, float).reshape(-1)
        if xs.shape != (self.config.n_in,):
            raise ValueError(f"x must have {self.config.n_in} values, got {xs.shape[0]}")
        if not np.all(np.isfinite(xs)):
            raise ValueError(f"x must be finite, got {list(xs)}")
        return xs / self._norm

    def activations(self, x) -> np.ndarray:
        """Every field's activation at ``x``."""
        return self._weights(self._scaled(x))

    def _weights(self, xs: np.ndarray) -> np.ndarray:
        dx = xs - self._c
        return np.exp(-0.5 * np.sum(self._d * dx * dx, axis=1))

    def _predict(self, xs: np.ndarray, ws: np.ndarray) -> float:
        num = den = 0.0
        for k in np.flatnonzero(ws > self.config.w_cutoff):
            w = float(ws[k])
            num += w * self.fields[k].predict(xs)
            den += w
        return num / den if den > 0 else 0.0

    def predict(self, x) -> float:
        """The model's output at ``x``: 0 where no field is active."""
        xs = self._scaled(x)
        return self._predict(xs, self._weights(xs))

    def update(self, x, y: float) -> float:
        """Learn ``y`` at ``x``; returns the prediction at ``x`` before the update."""
        y = float(y)
        if not math.isfinite(y):
            raise ValueError(f"y must be finite, got {y}")
        xs = self._scaled(x)
        cfg = self.config
        ws = self._weights(xs)
        before = self._predict(xs, ws)
        for k in np.flatnonzero(ws > cfg.w_cutoff):
            self.fields[k].update(cfg, xs, y, float(ws[k]))
        if not np.any(ws > cfg.w_gen):
            if len(self.fields) < cfg.max_fields:
                rf = ReceptiveField.new(cfg, xs)
                rf.update(cfg, xs, y, 1.0)
                self.fields.append(rf)
                self._c = np.vstack([self._c, rf.c])
                self._d = np.vstack([self._d, rf.d])
            else:
                self.refused += 1
        return before

    def centres(self) -> np.ndarray:
        """Field centres in the input's own units, (n_fields, n_in)."""
        return np.array([rf.c * self._norm for rf in self.fields]).reshape(-1, self.config.n_in)
