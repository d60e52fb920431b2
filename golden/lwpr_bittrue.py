"""LWPR, bit-true: the balance learner's map as a sequential fixed-point datapath.

The float reference is :mod:`gaitcore.golden.lwpr` (its docstring has the equations and our
reading of the 2005 paper); this module is the specification of the core that will run it:
every word's format, every rounding, every saturation and every division, in the order a
sequential datapath takes them.  A core in ``hdl/`` must equal it bit for bit.

Conventions
-----------
Every product and sum is exact (a wide accumulator), then rounded half up once
(:func:`~gaitcore.golden.fixedpoint.round_shift`) and saturated to its destination format;
nothing wraps.  Every division is the divider of :func:`divide`: the exact quotient rounded
half up to the destination's fraction bits and saturated; a zero divisor gives 0 (an empty
statistic: the float model's ``SS = init_ss`` with ``SR = 0`` gives 0 there too).  All
divisors are non-negative.

Inputs and outputs
------------------
``x``: ``n_in`` words of :data:`X` (sQ4.16), the input already divided by ``norm_in``
(:meth:`LwprBitTrue.encode` does it in float for tests and the balance model; out-of-range
values saturate to the rails).  ``y``: a word of :data:`Y` (sQ4.16).  A code outside its
word is refused (``ValueError`` naming it); every word inside is defined.

A field's state (codes)
-----------------------
centre ``c`` (:data:`X`), ``W`` (:data:`W_SUM`), ``g = 1 - lambda`` (:data:`FORGET`), the
means ``x0`` (:data:`MEAN_X`) and ``b0`` (:data:`MEAN_Y`), and per projection ``r``: ``u_r``
(:data:`U`), ``SS_r`` (:data:`SS`), ``SR_r`` (:data:`SR`), ``SZ_r`` (:data:`SZ`), and the
quantities the prediction reads, refreshed at each update: the unit direction
``uh_r = u_r / |u_r|`` (:data:`U_HAT`), ``beta_r = SR_r / SS_r`` (:data:`BETA`) and
``p_r = SZ_r / SS_r`` (:data:`P`).  So the prediction needs no division but the last.

The statistics are kept as **weighted means**, not sums: ``u``, ``SS``, ``SR``, ``SZ``
divided by ``W``.  The float model's ratios (``beta``, ``p``, the direction of ``u``) are
unchanged by that common factor, and every statistic becomes one moving average::

    W <- W - g W + w;   a = w / W;   m <- m + a (m_new - m)

with ``a`` in (0, 1], so a mean always lies between its old value and the new sample: it
never saturates, and the words stay narrow however large ``W`` grows (up to ``1 / g``,
1e5 for the final forgetting factor; with no forgetting, ``lambda = 1``, ``W`` stops at
:data:`W_SUM`'s rail, 2**18, and the means then forget as with ``lambda = 1 - w / 2**18``).
The float model's ``init_ss`` (1e-10) has no counterpart: ``SS`` starts at 0 and the
divider's zero rule covers it.

The kernel (per field)
----------------------
``dx_j = x_j - c_j`` (:data:`DX`, exact), ``q = sat(round(sum_j D_j dx_j^2))`` in
:data:`~gaitcore.golden.lwpr_bittrue.KERNEL_Q` with ``D_j`` in :data:`D` (uQ10.8), then
``w = kernel_bittrue(q)`` (the 1,025-entry table with linear interpolation, 2 LSB of
``exp(-q/2)``).  A field takes part when its ``w`` code exceeds ``w_cutoff``'s code; a new
field is made when none exceeds ``w_gen``'s code (both rounded half up to :data:`KERNEL_W`).

Prediction
----------
For each field with ``w > w_cutoff``: ``z = x - x0`` (:data:`Z`), ``y_k = b0``
(:data:`Y_LOCAL`); for each projection ``s = sat(round(z . uh_r))`` (:data:`S`),
``y_k += round(beta_r s)``, ``z -= round(s p_r)`` (skipped after the last).  Then
``num = sum w y_k`` (:data:`ACC_NUM`), ``den = sum w`` (:data:`ACC_DEN`), both exact, and
``y = divide(num / den)`` in :data:`Y`; 0 when no field takes part.

Update with ``(x, y)``, per field with ``w > w_cutoff`` (the activations of all fields are
computed first, as in the float model)
----------------------------------------------------------------------------------------
1. ``W <- sat(W - round(g W) + w)``; ``a = divide(w / W)`` (:data:`RATE`, uQ1.40).
2. ``x0 <- x0 + round(a (x - x0))``, ``b0 <- b0 + round(a (y - b0))``.
3. ``z = x - round(x0)``, ``res = y - round(b0)`` (:data:`Z`, :data:`RES`).
4. For each projection: ``u_r <- u_r + round(a (sat(round(z res)) - u_r))``;
   ``|u_r| = isqrt_round(u_r . u_r)`` (:data:`U_NORM`); ``uh_r = divide(u_r / |u_r|)``;
   ``s = sat(round(z . uh_r))``; the means ``SS``, ``SR``, ``SZ`` step towards
   ``sat(round(s^2))``, ``sat(round(s res))``, ``sat(round(z s))``;
   ``beta_r = divide(SR / SS)``, ``p_r = divide(SZ / SS)``;
   ``z <- sat(z - round(s p_r))``, ``res <- sat(res - round(s beta_r))``.
5. ``g <- g - round(k_tau (g - g_final))`` with ``k_tau = 1 - tau`` (:data:`TAU_C`).

A new field (no ``w`` above ``w_gen``, fewer than ``max_fields`` in use): centre ``x``, all
statistics 0, ``g = 1 - init_lambda``, then one update with ``w = 1.0`` (its ``a`` is 1, so
``x0 = x`` and ``b0 = y``).  With every field in use the input is refused and counted.

The datapath (the core's plan; clocks at 100 MHz)
-------------------------------------------------
One sequential datapath shared by the kernel, the prediction and the update:

* **one multiplier-accumulator**, signed 48 x 48 bits into an exact accumulator (nine
  MULT18X18D of the LFE5U-25F's 28), every product of this module goes through it; we
  count :data:`MUL_CLOCKS` (4) per product, issue plus three pipeline stages, as if none
  overlapped;
* **one restoring divider** (``hdl/divider.py``), one quotient bit a clock on the
  magnitudes, the sign and the half-up rounding applied after (a negative dividend's floor
  is ``-trunc - (rem != 0)``): ``width + 3`` clocks (:func:`divide_clocks`; 44 for ``a``,
  29 for ``uh``, 35 for ``beta`` and ``p``, 23 for the final mean);
* **the square-root block** (``hdl/isqrt.py``, iterative, 60-bit radicand): 33 clocks;
* **the kernel table** (one block RAM read, 1 clock) and its interpolation product (through
  the multiplier).

:attr:`LwprBitTrue.ops` counts the operations the model performs; :func:`plan_clocks` turns
counts into clocks.  Per field (3 inputs, 3 projections): the kernel is 7 products and a
table read (29 clocks); its part of a prediction 19 products (76 clocks); its update 84
products, 22 divisions (1 into :data:`RATE`, 9 into :data:`U_HAT`, 3 into :data:`BETA`, 9
into :data:`P`) and 3 square roots (1,160 clocks).  With F fields of which A take part, a
prediction costs ``29 F + 76 A + 23`` clocks (the last term the final division) and an
update, which answers the prediction at its input first, ``29 F + 1,236 A + 23`` (+ 1,160
when it makes a field).  With 32 fields, all taking part (the worst case), a prediction is
3,383 clocks (34 us) and an update 40,503 (0.41 ms); a step of 40 states (0.5 s at 83.3 Hz)
learns in at most 16.2 ms, well inside the next step.  The LWPR core (``hdl/lwpr``) runs
one command at a time, so a query that arrives mid-update waits for that update (at most
0.41 ms); the balance core (``hdl/balance``) puts a waiting query before its next LWPR
command, so the activation query waits at most one prediction and one update (43,886
clocks of this plan, 0.44 ms of the 12 ms budget; 51,582 of the core's own, 0.52 ms at
100 MHz: ``Lwpr.command_clocks``).  The measured number of fields taking part on the
balance data, and the cores' own clocks, are in docs/balance.md.
"""

from __future__ import annotations

import math
import operator
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from gaitcore.golden.checks import check_range
from gaitcore.golden.fixedpoint import Fixed, register, round_shift
from gaitcore.golden.isqrt import IsqrtConfig, isqrt_round
from gaitcore.golden.lwpr import LwprConfig

__all__ = ["KERNEL_Q", "KERNEL_W", "KERNEL_SEGMENTS", "KERNEL_FRAC_BITS", "kernel_table",
           "kernel_bittrue", "X", "Y", "DX", "D", "W_SUM", "FORGET", "RATE", "MEAN_X",
           "MEAN_Y", "Z", "RES", "S", "U", "U_NORM", "U_HAT", "SS", "SR", "SZ", "BETA", "P",
           "Y_LOCAL", "ACC_NUM", "ACC_DEN", "TAU_C", "MAX_FIELDS", "MUL_CLOCKS",
           "SQRT_CLOCKS", "mean_step", "kernel_q", "divide", "divide_clocks", "plan_clocks",
           "LwprCodes", "FieldCodes", "LwprBitTrue"]

KERNEL_Q = register(Fixed(False, 4, 16, name="lwpr_kernel_q", unit="1",
                          meaning="LWPR kernel's argument q = sum D (x - c)^2, saturating at 16"))
KERNEL_W = register(Fixed(False, 1, 16, name="lwpr_kernel_w", unit="1",
                          meaning="LWPR receptive field's activation exp(-q/2)"))
KERNEL_SEGMENTS = 1024
#: Bits of ``q`` below the table index.
KERNEL_FRAC_BITS = KERNEL_Q.width - (KERNEL_SEGMENTS.bit_length() - 1)

X = register(Fixed(True, 4, 16, name="lwpr_x", unit="1",
                   meaning="LWPR input x / norm_in, and a field's centre"))
Y = register(Fixed(True, 4, 16, name="lwpr_y", unit="1",
                   meaning="LWPR output and training target (the balance map's activation)"))
DX = register(Fixed(True, 5, 16, name="lwpr_dx", unit="1",
                    meaning="LWPR kernel's x - c (exact difference of two lwpr_x)"))
D = register(Fixed(False, 10, 8, name="lwpr_d", unit="1",
                   meaning="LWPR distance metric's diagonal (fixed kernel: init_d)"))
W_SUM = register(Fixed(False, 18, 16, name="lwpr_w_sum", unit="1",
                       meaning="LWPR field's forgotten sum of activations W"))
FORGET = register(Fixed(False, 0, 36, name="lwpr_forget", unit="1",
                        meaning="LWPR field's 1 - lambda (forgetting)"))
RATE = register(Fixed(False, 1, 40, name="lwpr_rate", unit="1",
                      meaning="LWPR moving-average weight a = w / W of one update"))
MEAN_X = register(Fixed(True, 4, 32, name="lwpr_mean_x", unit="1",
                        meaning="LWPR field's weighted mean input x0"))
MEAN_Y = register(Fixed(True, 4, 32, name="lwpr_mean_y", unit="1",
                        meaning="LWPR field's weighted mean output b0"))
Z = register(Fixed(True, 6, 24, name="lwpr_z", unit="1",
                   meaning="LWPR centred input x - x0 and its residual along the projections"))
RES = register(Fixed(True, 6, 24, name="lwpr_res", unit="1",
                     meaning="LWPR output residual y - b0 along the projections"))
S = register(Fixed(True, 7, 24, name="lwpr_s", unit="1",
                   meaning="LWPR projection s = z . u / |u|"))
U = register(Fixed(True, 4, 26, name="lwpr_u", unit="1",
                   meaning="LWPR projection direction u / W (weighted mean of z res)"))
U_NORM = register(Fixed(False, 5, 26, name="lwpr_u_norm", unit="1",
                        meaning="LWPR |u| / W, rounded square root of u . u"))
U_HAT = register(Fixed(True, 2, 24, name="lwpr_u_hat", unit="1",
                       meaning="LWPR unit projection direction u / |u|"))
SS = register(Fixed(False, 8, 32, name="lwpr_ss", unit="1",
                    meaning="LWPR SS / W, weighted mean of s^2"))
SR = register(Fixed(True, 8, 32, name="lwpr_sr", unit="1",
                    meaning="LWPR SR / W, weighted mean of s res"))
SZ = register(Fixed(True, 8, 32, name="lwpr_sz", unit="1",
                    meaning="LWPR SZ / W, weighted mean of z s"))
BETA = register(Fixed(True, 8, 24, name="lwpr_beta", unit="1",
                      meaning="LWPR regression coefficient beta = SR / SS"))
P = register(Fixed(True, 8, 24, name="lwpr_p", unit="1",
                   meaning="LWPR input reduction p = SZ / SS"))
Y_LOCAL = register(Fixed(True, 8, 24, name="lwpr_y_local", unit="1",
                         meaning="LWPR one field's local prediction"))
ACC_NUM = register(Fixed(True, 18, 40, name="lwpr_acc_num", unit="1",
                         meaning="LWPR prediction's sum of w y_k (exact, up to 255 fields)"))
ACC_DEN = register(Fixed(False, 9, 16, name="lwpr_acc_den", unit="1",
                         meaning="LWPR prediction's sum of w (exact, up to 255 fields)"))
TAU_C = register(Fixed(False, 1, 40, name="lwpr_tau_c", unit="1",
                       meaning="LWPR constant 1 - tau_lambda (the forgetting factor's rate)"))

#: The accumulators ACC_NUM and ACC_DEN hold this many fields' terms exactly.
MAX_FIELDS = 255
#: Clocks counted per product on the 48 x 48 multiplier-accumulator (no overlap).
MUL_CLOCKS = 4
#: The iterative square root of a 60-bit radicand (hdl/isqrt.py).
SQRT_CLOCKS = IsqrtConfig(60).latency("iterative")


def kernel_table() -> np.ndarray:
    """``E[i]``, i = 0 .. KERNEL_SEGMENTS, as KERNEL_W codes."""
    h = 2.0 ** KERNEL_Q.int_bits / KERNEL_SEGMENTS
    scale = 2 ** KERNEL_W.frac_bits
    return np.array([math.floor(math.exp(-i * h / 2) * scale + 0.5)
                     for i in range(KERNEL_SEGMENTS + 1)], dtype=np.int64)


_TABLE = kernel_table()


def kernel_bittrue(q):
    """``exp(-q/2)`` for KERNEL_Q codes (int or array; saturated to the format first)."""
    q = KERNEL_Q.saturate(np.asarray(q, dtype=np.int64))
    i = q >> KERNEL_FRAC_BITS
    f = q & ((1 << KERNEL_FRAC_BITS) - 1)
    e0, e1 = _TABLE[i], _TABLE[i + 1]
    w = e0 - round_shift((e0 - e1) * f, KERNEL_FRAC_BITS)
    return w if np.ndim(w) else int(w)


def divide(num: int, num_frac: int, den: int, den_frac: int, out: Fixed) -> int:
    """The divider: ``num / den`` (codes with the given fraction bits) rounded half up to
    ``out``'s fraction bits and saturated; 0 when ``den`` is 0.  ``den >= 0``."""
    if den < 0:
        raise ValueError(f"den must be >= 0, got {den}")
    if den == 0:
        return 0
    k = out.frac_bits - num_frac + den_frac
    n, d = (num << (k + 1), den) if k >= 0 else (num << 1, den << -k)
    return out.saturate(((n // d) + 1) >> 1)


def divide_clocks(out: Fixed) -> int:
    """Clocks of one division into ``out`` (``hdl/divider.py``): a load, ``out.width + 1``
    quotient bits (the last one the rounding's), then sign, rounding and saturation."""
    return out.width + 3


#: Clocks per operation kind (plan_clocks).
_CLOCKS = {"mul": MUL_CLOCKS, "sqrt": SQRT_CLOCKS, "table": 1,
           "div_rate": divide_clocks(RATE), "div_u_hat": divide_clocks(U_HAT),
           "div_beta": divide_clocks(BETA), "div_p": divide_clocks(P),
           "div_y": divide_clocks(Y)}


def plan_clocks(ops: Counter) -> int:
    """Clocks the sequential datapath spends on the operations counted in ``ops``."""
    unknown = set(ops) - set(_CLOCKS)
    if unknown:
        raise ValueError(f"ops has unknown operations {sorted(unknown)}; "
                         f"known: {sorted(_CLOCKS)}")
    return sum(_CLOCKS[k] * n for k, n in ops.items())


@dataclass(frozen=True)
class LwprCodes:
    """One LwprConfig's constants as codes, checked against what the formats hold."""
    d: tuple[int, ...]
    w_cutoff: int
    w_gen: int
    g_init: int
    g_final: int
    k_tau: int

    @classmethod
    def of(cls, cfg: LwprConfig) -> LwprCodes:
        for j, v in enumerate(cfg.init_d):
            check_range(f"init_d[{j}]", v, D.lsb, D.max_value)
        check_range("max_fields", cfg.max_fields, 1, MAX_FIELDS)
        check_range("w_cutoff", cfg.w_cutoff, KERNEL_W.lsb, 1.0)
        return cls(d=tuple(D.to_int(v) for v in cfg.init_d),
                   w_cutoff=_code_at_or_below(cfg.w_cutoff),
                   w_gen=_code_at_or_below(cfg.w_gen),
                   g_init=FORGET.to_int(1 - cfg.init_lambda),
                   g_final=FORGET.to_int(1 - cfg.final_lambda),
                   k_tau=TAU_C.to_int(1 - cfg.tau_lambda))


def _code_at_or_below(v: float) -> int:
    """The largest :data:`KERNEL_W` code at or below ``v``: ``w > v`` is ``code > this``."""
    return math.floor(v * 2 ** KERNEL_W.frac_bits)


def _zeros(n: int) -> list[list[int]]:
    return [[0] * n for _ in range(n)]


def _sat(fmt: Fixed, v: int) -> int:
    return min(max(v, fmt.min_int), fmt.max_int)


def mean_step(mean: int, new: int, a: int) -> int:
    """The moving average's step ``mean + round(a (new - mean))`` (``a`` a :data:`RATE`
    code, the means' fraction bits unchanged); for ``0 <= a <= 1`` it lies between the two."""
    return mean + round_shift(a * (new - mean), RATE.frac_bits)


def kernel_q(dx, d) -> np.ndarray:
    """``q = sat(round(sum_j D_j dx_j^2))`` in :data:`KERNEL_Q` for :data:`DX` codes ``dx``
    (rows of ``n_in``) and :data:`D` codes ``d``; the sum is exact (below ``2**61``:
    ``|dx| <= 2**20``, ``D < 2**18``, ``n_in <= 8``)."""
    dx = np.asarray(dx, dtype=np.int64)
    acc = np.sum(np.asarray(d, dtype=np.int64) * dx * dx, axis=-1)
    shift = 2 * DX.frac_bits + D.frac_bits - KERNEL_Q.frac_bits
    return np.minimum(round_shift(acc, shift), KERNEL_Q.max_int)


@dataclass
class FieldCodes:
    """One receptive field's state, as integer codes (module docstring)."""
    c: list[int]
    g: int
    W: int = 0
    x0: list[int] = field(default_factory=list)
    b0: int = 0
    u: list[list[int]] = field(default_factory=list)
    ss: list[int] = field(default_factory=list)
    sr: list[int] = field(default_factory=list)
    sz: list[list[int]] = field(default_factory=list)
    u_hat: list[list[int]] = field(default_factory=list)
    beta: list[int] = field(default_factory=list)
    p: list[list[int]] = field(default_factory=list)
    n_data: int = 0

    @classmethod
    def new(cls, c: list[int], g: int) -> FieldCodes:
        n = len(c)
        return cls(c=list(c), g=g, x0=[v << (MEAN_X.frac_bits - X.frac_bits) for v in c],
                   u=_zeros(n), ss=[0] * n, sr=[0] * n, sz=_zeros(n), u_hat=_zeros(n),
                   beta=[0] * n, p=_zeros(n))


class LwprBitTrue:
    """The LWPR map on codes (module docstring): ``predict(x)``, ``update(x, y)``.

    Parameters
    ----------
    config : LwprConfig
        The float model's settings; ``init_d`` must lie within :data:`D`, ``max_fields``
        within 1..255, ``w_cutoff`` at or above one :data:`KERNEL_W` LSB.

    Attributes
    ----------
    fields : list of FieldCodes
    refused : int
        Inputs that would have created a field while ``max_fields`` were in use.
    ops : Counter
        Operations performed so far, by kind (:func:`plan_clocks`).
    """

    def __init__(self, config: LwprConfig = LwprConfig()):
        self.config = config
        self.codes = LwprCodes.of(config)
        self.fields: list[FieldCodes] = []
        self.refused = 0
        self.ops: Counter = Counter()
        self._c = np.empty((0, config.n_in), dtype=np.int64)
        self._d = np.asarray(self.codes.d, dtype=np.int64)

    # --- words ---------------------------------------------------------------------------
    def encode(self, x) -> list[int]:
        """Float input (the float model's units) to :data:`X` codes: divided by
        ``norm_in``, rounded half up, saturated."""
        xs = np.asarray(x, float).reshape(-1) / np.asarray(self.config.norm_in)
        return [int(v) for v in X.to_int(xs)]

    def _check_x(self, x) -> list[int]:
        xs = [operator.index(v) for v in x]
        if len(xs) != self.config.n_in:
            raise ValueError(f"x must have {self.config.n_in} codes, got {len(xs)}")
        X.check_code(np.asarray(xs), "x")
        return xs

    # --- kernel --------------------------------------------------------------------------
    def activations(self, x) -> np.ndarray:
        """Every field's activation code (:data:`KERNEL_W`) at the codes ``x``."""
        return self._weights(self._check_x(x))

    def _weights(self, x: list[int]) -> np.ndarray:
        n_f, n = len(self.fields), self.config.n_in
        self.ops["mul"] += n_f * (2 * n + 1)     # dx^2, D dx^2, the interpolation
        self.ops["table"] += n_f
        q = kernel_q(np.asarray(x, dtype=np.int64) - self._c, self._d)
        return np.asarray(kernel_bittrue(q), dtype=np.int64).reshape(n_f)

    # --- prediction ----------------------------------------------------------------------
    def _field_predict(self, f: FieldCodes, x: list[int]) -> int:
        n = self.config.n_in
        up = Z.frac_bits - X.frac_bits
        z = [_sat(Z, (x[j] << up) - round_shift(f.x0[j], MEAN_X.frac_bits - Z.frac_bits))
             for j in range(n)]
        y = round_shift(f.b0, MEAN_Y.frac_bits - Y_LOCAL.frac_bits)
        for r in range(n):
            s = _sat(S, round_shift(sum(z[j] * f.u_hat[r][j] for j in range(n)),
                                    U_HAT.frac_bits))
            y = _sat(Y_LOCAL, y + round_shift(f.beta[r] * s, BETA.frac_bits))
            self.ops["mul"] += n + 1
            if r + 1 < n:
                z = [_sat(Z, z[j] - round_shift(s * f.p[r][j], P.frac_bits)) for j in range(n)]
                self.ops["mul"] += n
        return y

    def _predict(self, x: list[int], ws: np.ndarray) -> int:
        num = den = 0
        for k in np.flatnonzero(ws > self.codes.w_cutoff):
            w = int(ws[k])
            num += w * self._field_predict(self.fields[k], x)
            den += w
            self.ops["mul"] += 1
        if den == 0:
            return 0
        self.ops["div_y"] += 1
        return divide(num, KERNEL_W.frac_bits + Y_LOCAL.frac_bits, den, KERNEL_W.frac_bits, Y)

    def predict(self, x) -> int:
        """The :data:`Y` code of the map at the :data:`X` codes ``x`` (0 where no field is
        active)."""
        x = self._check_x(x)
        return self._predict(x, self._weights(x))

    # --- update --------------------------------------------------------------------------
    def _field_update(self, f: FieldCodes, x: list[int], y: int, w: int) -> None:
        n, ops = self.config.n_in, self.ops
        f.W = _sat(W_SUM, f.W - round_shift(f.g * f.W, FORGET.frac_bits) + w)
        a = divide(w, KERNEL_W.frac_bits, f.W, W_SUM.frac_bits, RATE)
        ops["mul"] += 1
        ops["div_rate"] += 1
        mx = MEAN_X.frac_bits - X.frac_bits
        f.x0 = [mean_step(f.x0[j], x[j] << mx, a) for j in range(n)]
        f.b0 = mean_step(f.b0, y << (MEAN_Y.frac_bits - Y.frac_bits), a)
        ops["mul"] += n + 1
        z = [_sat(Z, (x[j] << (Z.frac_bits - X.frac_bits))
                  - round_shift(f.x0[j], MEAN_X.frac_bits - Z.frac_bits)) for j in range(n)]
        res = _sat(RES, (y << (RES.frac_bits - Y.frac_bits))
                   - round_shift(f.b0, MEAN_Y.frac_bits - RES.frac_bits))
        zr_shift = Z.frac_bits + RES.frac_bits - U.frac_bits
        s_shift = 2 * S.frac_bits - SS.frac_bits
        for r in range(n):
            u = f.u[r]
            for j in range(n):
                u[j] = mean_step(u[j], _sat(U, round_shift(z[j] * res, zr_shift)), a)
            norm = isqrt_round(sum(v * v for v in u))
            f.u_hat[r] = [divide(v, U.frac_bits, norm, U_NORM.frac_bits, U_HAT) for v in u]
            s = _sat(S, round_shift(sum(z[j] * f.u_hat[r][j] for j in range(n)),
                                    U_HAT.frac_bits))
            f.ss[r] = mean_step(f.ss[r], _sat(SS, round_shift(s * s, s_shift)), a)
            f.sr[r] = mean_step(f.sr[r], _sat(SR, round_shift(s * res, s_shift)), a)
            f.sz[r] = [mean_step(f.sz[r][j], _sat(SZ, round_shift(z[j] * s, s_shift)), a)
                       for j in range(n)]
            f.beta[r] = divide(f.sr[r], SR.frac_bits, f.ss[r], SS.frac_bits, BETA)
            f.p[r] = [divide(v, SZ.frac_bits, f.ss[r], SS.frac_bits, P) for v in f.sz[r]]
            z = [_sat(Z, z[j] - round_shift(s * f.p[r][j], P.frac_bits)) for j in range(n)]
            res = _sat(RES, res - round_shift(s * f.beta[r], BETA.frac_bits))
            # u: n products z res, n steps; |u|^2: n; s: n; SS and SR: a product and a
            # step each; SZ: n and n; z and res: n + 1
            ops["mul"] += 2 * n + n + n + 4 + 2 * n + n + 1
            ops["sqrt"] += 1
            ops["div_u_hat"] += n
            ops["div_beta"] += 1
            ops["div_p"] += n
        f.g = f.g - round_shift(self.codes.k_tau * (f.g - self.codes.g_final), TAU_C.frac_bits)
        ops["mul"] += 1
        f.n_data += 1

    def update(self, x, y) -> int:
        """Learn the :data:`Y` code ``y`` at the :data:`X` codes ``x``; returns the
        prediction at ``x`` before the update."""
        x = self._check_x(x)
        y = operator.index(y)
        Y.check_code(y, "y")
        ws = self._weights(x)
        before = self._predict(x, ws)
        for k in np.flatnonzero(ws > self.codes.w_cutoff):
            self._field_update(self.fields[k], x, y, int(ws[k]))
        if not np.any(ws > self.codes.w_gen):
            if len(self.fields) < self.config.max_fields:
                f = FieldCodes.new(x, self.codes.g_init)
                self._field_update(f, x, y, 1 << KERNEL_W.frac_bits)
                self.fields.append(f)
                self._c = np.vstack([self._c, np.asarray(x, dtype=np.int64)])
            else:
                self.refused += 1
        return before

    def centres(self) -> np.ndarray:
        """Field centres as :data:`X` codes, (n_fields, n_in)."""
        return self._c.copy()
