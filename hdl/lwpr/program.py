"""The LWPR core's microprogram: the bit-true model's operations as straight-line routines.

Each routine (the kernel of one field, its share of a prediction, its update, a new
field's reset, the command's prologue) is a list of :class:`Instr` executed in order by
the datapath (:mod:`.datapath`); the sequencer (:mod:`.core`) decides which routine runs
on which field.  The routines are written from :mod:`gaitcore.golden.lwpr_bittrue`'s
equations with its formats, and rely on two identities of round half up
(``rs(v, k) = floor((v + 2**(k-1)) / 2**k)``, ``k >= 1``):

* ``m + rs(v, k) = rs(m 2**k + v, k)``: a term added to a rounded product is one more
  product with a power-of-two constant in the same sum;
* ``m - rs(v, k) = rs(m 2**k - v - 1, k)``: a rounded product subtracted is the same sum
  with the store's ``bias`` of -1.

So every step of the model is one exact sum of products (``MAC``) closed by one store
(``STO``: ``+ bias``, rounded half up by ``shift``, saturated to the destination's format
or, where the model does not saturate, checked to fit it), a division (``DIV``, the
divider of :mod:`gaitcore.hdl.divider`), a square root of the sum (``SQRT``) or the
kernel's table read (``TAB``).  :func:`execute` runs the same instructions in Python: the
program is checked against the model on long traces without the simulator, and the core
is checked against the model with it.

Timing (the builder inserts ``NOP``\\ s): a value stored by instruction ``i`` is read by
instruction ``j >= i + STORE_DISTANCE`` (9: the memories are read in stage 1, the store
writes in stage 9 of the datapath's pipeline, :mod:`.datapath`); ``TAB``'s outputs by
``j >= i + TABLE_DISTANCE`` (3).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from gaitcore.golden.fixedpoint import Fixed
from gaitcore.golden.isqrt import isqrt_round
from gaitcore.golden.lwpr import LwprConfig
from gaitcore.golden.lwpr_bittrue import (BETA, DX, D, FORGET, KERNEL_FRAC_BITS, KERNEL_Q,
                                          KERNEL_W, MEAN_X, MEAN_Y, P, RATE, RES, S, SR, SS,
                                          SZ, TAU_C, U, U_HAT, U_NORM, W_SUM, X, Y, Y_LOCAL, Z,
                                          LwprCodes, divide, kernel_table)

__all__ = ["Op", "Unit", "Region", "Reg", "Instr", "Program", "RATE_NUM", "RATE_OUT",
           "DIVISIONS", "OPERAND_STAGE", "PRODUCT_CLOCKS", "ACCUMULATE_STAGE", "STORE_STAGE",
           "STORE_DISTANCE", "TABLE_DISTANCE", "execute", "Machine", "command"]


class Op(enum.IntEnum):
    NOP = 0
    MAC = 1     # acc += (-1)**neg a b
    MACN = 2    # num += a b (the prediction's numerator)
    STO = 3     # d = sat(rs(acc + bias, shift)); acc = 0
    DIV = 4     # d = divide(a / b) on divider ``unit``
    SQRT = 5    # d = isqrt_round(acc); acc = 0
    TAB = 6     # E0, DE, F from the kernel table at q = a
    END = 7


class Unit(enum.IntEnum):
    RATE = 0
    U_HAT = 1
    BETA = 2     # beta = SR / SS and p = SZ / SS (the same formats)


class Region(enum.IntEnum):
    FIELD = 0    # the current field's words in the field memory
    GLOBAL = 1   # constants and scratch
    SPECIAL = 2  # the command's x and y, the table's outputs


#: The rate's division on the signed divider: a and w are unsigned in the model, in range.
RATE_NUM = Fixed(True, KERNEL_W.int_bits + 1, KERNEL_W.frac_bits)
RATE_OUT = Fixed(True, RATE.int_bits + 1, RATE.frac_bits)
#: unit -> (dividend, divisor, quotient) formats.
DIVISIONS = {Unit.RATE: (RATE_NUM, W_SUM, RATE_OUT), Unit.U_HAT: (U, U_NORM, U_HAT),
             Unit.BETA: (SR, SS, BETA)}


def _same(a: Fixed, b: Fixed) -> bool:
    return (a.signed, a.int_bits, a.frac_bits) == (b.signed, b.int_bits, b.frac_bits)


# p = SZ / SS runs on beta's divider.
if not (_same(SZ, SR) and _same(P, BETA)):
    raise ImportError("the LWPR core divides SZ / SS on the SR / SS divider: the formats "
                      "of lwpr_sz and lwpr_p must equal those of lwpr_sr and lwpr_beta")

#: The datapath's pipeline (:mod:`.datapath`), stage k of an instruction k clocks after
#: its fetch (the ROM's word registered, one clock more): 1 the instruction and the
#: memories' addresses; 2 the memories' words and the
#: operands' selection; 3 the operands registered (the kernel table's address); 3 +
#: PRODUCT_CLOCKS the product (the accumulator; a store's rounding constant added);
#: then the store's shift; then its saturation and the write (a division or a root held
#: here until its unit answers).
OPERAND_STAGE = 3
#: Clocks of the signed tiled multiplier on the datapath's operand width (36-52 bits).
PRODUCT_CLOCKS = 4
ACCUMULATE_STAGE = OPERAND_STAGE + PRODUCT_CLOCKS
STORE_STAGE = ACCUMULATE_STAGE + 2
#: Instructions from a store to the first that may read its destination (read in stage 1,
#: the memories not transparent).
STORE_DISTANCE = STORE_STAGE
#: Instructions from ``TAB`` to the first that may use its outputs: the table is read in
#: the operand stage and its words registered in the next, valid from stage
#: OPERAND_STAGE + 2 of the ``TAB``; a reader selects them in its stage 2.
TABLE_DISTANCE = OPERAND_STAGE

#: Special operands (Region.SPECIAL slots): x_0 .. x_{n-1}, then these.
SPECIAL_Y, SPECIAL_E0, SPECIAL_DE, SPECIAL_F = range(4)


@dataclass(frozen=True)
class Reg:
    region: Region
    slot: int
    fmt: Fixed
    name: str


@dataclass(frozen=True)
class Instr:
    op: Op
    a: Reg | None = None
    b: Reg | None = None
    d: Reg | None = None
    neg: bool = False
    shift: int = 0
    bias: bool = False
    sat: bool = False
    cap: bool = False
    unit: Unit = Unit.RATE


def _c(k: int) -> Fixed:
    return Fixed(True, k + 2, 0, name=f"2**{k}")


class _Builder:
    def __init__(self, prog: Program):
        self.p = prog
        self.code: list[Instr] = []
        self.ready: dict[tuple, int] = {}

    def _wait(self, *regs):
        need = max([self.ready.get((r.region, r.slot), 0) for r in regs if r is not None],
                   default=0)
        while len(self.code) < need:
            self.code.append(Instr(Op.NOP))

    def _emit(self, ins: Instr, after: int = STORE_DISTANCE):
        self.code.append(ins)
        if ins.d is not None:
            self.ready[(ins.d.region, ins.d.slot)] = len(self.code) - 1 + after

    def mac(self, a, b, neg=False, op=Op.MAC):
        self._wait(a, b)
        self._emit(Instr(op, a=a, b=b, neg=neg))

    def sto(self, d, shift=0, sat=False, bias=False, cap=False):
        if bias and shift < 1:
            raise AssertionError("the bias identity needs a shift of at least 1")
        self._emit(Instr(Op.STO, d=d, shift=shift, sat=sat, bias=bias, cap=cap))

    def div(self, unit, d, a, b):
        self._wait(a, b)
        self._emit(Instr(Op.DIV, a=a, b=b, d=d, unit=unit))

    def sqrt(self, d):
        self._emit(Instr(Op.SQRT, d=d))

    def tab(self, q):
        self._wait(q)
        self.code.append(Instr(Op.TAB, a=q))
        for s in (SPECIAL_E0, SPECIAL_DE, SPECIAL_F):
            self.ready[(Region.SPECIAL, self.p.n + s)] = len(self.code) - 1 + TABLE_DISTANCE

    def end(self):
        self.code.append(Instr(Op.END))
        return self.code

    # -- the model's recurring forms
    def mean_step(self, m, new):
        """``m <- m + rs(a (new - m))``: rs(m 2**40 + a new - a m, 40), exact."""
        p = self.p
        self.mac(m, p.const(RATE.frac_bits))
        self.mac(p.a, new)
        self.mac(p.a, m, neg=True)
        self.sto(m, RATE.frac_bits)

    def minus_product(self, v, s, c, frac, fmt_sat=True):
        """``v <- sat(v - rs(s c, frac))``."""
        self.mac(v, self.p.const(frac))
        self.mac(s, c, neg=True)
        self.sto(v, frac, sat=fmt_sat, bias=True)


class Program:
    """Register allocation and the routines for one configuration.

    Parameters
    ----------
    config : LwprConfig
        The learner's settings (``n_in`` inputs and projections, the constants).

    Attributes
    ----------
    routines : dict of str -> list of Instr
        ``prologue``, ``kernel``, ``predict``, ``update``, ``create``.
    code : list of Instr
        The routines one after another; ``entry[name]`` is each one's first address.
    field_slots, global_slots, special_slots : int
        Words per field, constants and scratch, special operands.
    width : int
        The widest word stored (signed): the memories' and the multiplier's operand width.
    global_init : list of int
        The global memory's contents at configuration (constants; scratch 0).
    """

    def __init__(self, config: LwprConfig):
        if not isinstance(config, LwprConfig):
            raise TypeError(f"config must be an LwprConfig, got {config!r}")
        self.config = config
        self.codes = LwprCodes.of(config)
        n = self.n = config.n_in
        self._slots = {Region.FIELD: 0, Region.GLOBAL: 0}
        self.global_init: list[int] = []
        self._consts: dict[int, Reg] = {}
        F, G = Region.FIELD, Region.GLOBAL
        # field state (golden/lwpr_bittrue.py FieldCodes) and its activation
        self.c = [self._reg(F, X, f"c{j}") for j in range(n)]
        self.g = self._reg(F, FORGET, "g")
        self.W = self._reg(F, W_SUM, "W")
        self.x0 = [self._reg(F, MEAN_X, f"x0_{j}") for j in range(n)]
        self.b0 = self._reg(F, MEAN_Y, "b0")
        self.u = [[self._reg(F, U, f"u{r}_{j}") for j in range(n)] for r in range(n)]
        self.ss = [self._reg(F, SS, f"ss{r}") for r in range(n)]
        self.sr = [self._reg(F, SR, f"sr{r}") for r in range(n)]
        self.sz = [[self._reg(F, SZ, f"sz{r}_{j}") for j in range(n)] for r in range(n)]
        self.uh = [[self._reg(F, U_HAT, f"uh{r}_{j}") for j in range(n)] for r in range(n)]
        self.beta = [self._reg(F, BETA, f"beta{r}") for r in range(n)]
        self.p = [[self._reg(F, P, f"p{r}_{j}") for j in range(n)] for r in range(n)]
        self.w = self._reg(F, KERNEL_W, "w")
        # constants
        self.one = self.const(0)
        self.d = [self._reg(G, D, f"D{j}", self.codes.d[j]) for j in range(n)]
        self.g_final = self._reg(G, FORGET, "g_final", self.codes.g_final)
        self.g_init = self._reg(G, FORGET, "g_init", self.codes.g_init)
        self.k_tau = self._reg(G, TAU_C, "k_tau", self.codes.k_tau)
        self.w_new = self._reg(G, KERNEL_W, "w_new", 1 << KERNEL_W.frac_bits)
        # scratch
        self.dx = [self._reg(G, DX, f"dx{j}") for j in range(n)]
        ddx = Fixed(True, D.int_bits + 1 + DX.int_bits, D.frac_bits + DX.frac_bits)
        self.ddx = [self._reg(G, ddx, f"ddx{j}") for j in range(n)]
        self.q = self._reg(G, KERNEL_Q, "q")
        self.xs = [self._reg(G, MEAN_X, f"xs{j}") for j in range(n)]
        self.ys = self._reg(G, MEAN_Y, "ys")
        self.z = [self._reg(G, Z, f"z{j}") for j in range(n)]
        self.res = self._reg(G, RES, "res")
        self.s = self._reg(G, S, "s")
        self.yl = self._reg(G, Y_LOCAL, "y_local")
        self.a = self._reg(G, RATE_OUT, "a")
        self.norm = self._reg(G, U_NORM, "norm")
        self.t_u = [self._reg(G, U, f"t_u{j}") for j in range(n)]
        self.t_ss = self._reg(G, SS, "t_ss")
        self.t_sr = self._reg(G, SR, "t_sr")
        self.t_sz = [self._reg(G, SZ, f"t_sz{j}") for j in range(n)]
        self.gd = self._reg(G, Fixed(True, FORGET.int_bits + 1, FORGET.frac_bits), "g_diff")
        # special operands
        Sp = Region.SPECIAL
        self.x = [Reg(Sp, j, X, f"x{j}") for j in range(n)]
        self.y = Reg(Sp, n + SPECIAL_Y, Y, "y")
        table = kernel_table()
        de_max = int(max(table[:-1] - table[1:]))
        self.e0 = Reg(Sp, n + SPECIAL_E0, KERNEL_W, "e0")
        self.de = Reg(Sp, n + SPECIAL_DE, Fixed(False, de_max.bit_length(), 0), "de")
        self.f = Reg(Sp, n + SPECIAL_F, Fixed(False, KERNEL_FRAC_BITS, 0), "f")
        self.special_slots = n + 4

        self.routines = {"prologue": self._prologue(), "kernel": self._kernel(),
                         "predict": self._predict(), "update": self._update(),
                         "create": self._create()}
        self.code, self.entry = [], {}
        for name, r in self.routines.items():
            self.entry[name] = len(self.code)
            self.code.extend(r)
        self.field_slots = self._slots[F]
        self.global_slots = self._slots[G]
        regs = [i.d for i in self.code if i.d is not None] + [i.a for i in self.code if i.a] \
            + [i.b for i in self.code if i.b]
        self.width = max(r.fmt.width + (0 if r.fmt.signed else 1) for r in regs)

    def _state_regs(self) -> list[tuple[str, object]]:
        """The field memory's model state: (FieldCodes attribute, its Reg or nested lists
        of Regs as the attribute nests its codes)."""
        return [("c", self.c), ("g", self.g), ("W", self.W), ("x0", self.x0),
                ("b0", self.b0), ("u", self.u), ("ss", self.ss), ("sr", self.sr),
                ("sz", self.sz), ("u_hat", self.uh), ("beta", self.beta), ("p", self.p)]

    @property
    def slot_names(self) -> list[str]:
        """Each field memory slot's name (``c0``, ``g``, ``u1_2``, ...; ``w`` is the
        kernel's last activation, scratch, not the model's state)."""
        names = [""] * self.field_slots
        for r in [self.w] + [r for _, regs in self._state_regs() for r in _flat(regs)]:
            names[r.slot] = r.name
        return names

    def field_image(self, fc) -> dict[int, int]:
        """The words a field's memory slots hold for the model's field ``fc``
        (:class:`~gaitcore.golden.lwpr_bittrue.FieldCodes`): slot -> code, every slot
        of the model's state (all but the scratch ``w``); the bit-true counterpart of
        the core's read-out port (``dump_req``/``dump``)."""
        out = {}
        for attr, regs in self._state_regs():
            for r, v in zip(_flat(regs), _flat(getattr(fc, attr))):
                out[r.slot] = int(v)
        return out

    def _reg(self, region, fmt, name, init=0) -> Reg:
        r = Reg(region, self._slots[region], fmt, name)
        self._slots[region] += 1
        if region == Region.GLOBAL:
            self.global_init.append(init)
        return r

    def const(self, k: int) -> Reg:
        """The constant ``2**k``."""
        if k not in self._consts:
            self._consts[k] = self._reg(Region.GLOBAL, _c(k), f"two_{k}", 1 << k)
        return self._consts[k]

    # --- routines --------------------------------------------------------------------
    def _prologue(self):
        b = _Builder(self)
        for j in range(self.n):
            b.mac(self.x[j], self.const(MEAN_X.frac_bits - X.frac_bits))
            b.sto(self.xs[j])
        b.mac(self.y, self.const(MEAN_Y.frac_bits - Y.frac_bits))
        b.sto(self.ys)
        return b.end()

    def _kernel(self):
        b, n = _Builder(self), self.n
        for j in range(n):
            b.mac(self.x[j], self.one)
            b.mac(self.c[j], self.one, neg=True)
            b.sto(self.dx[j])
        for j in range(n):
            b.mac(self.d[j], self.dx[j])
            b.sto(self.ddx[j])
        for j in range(n):
            b.mac(self.ddx[j], self.dx[j])
        b.sto(self.q, 2 * DX.frac_bits + D.frac_bits - KERNEL_Q.frac_bits, sat=True)
        b.tab(self.q)
        # w = e0 - rs(de f, KERNEL_FRAC_BITS)
        b.mac(self.e0, self.const(KERNEL_FRAC_BITS))
        b.mac(self.de, self.f, neg=True)
        b.sto(self.w, KERNEL_FRAC_BITS, bias=True, cap=True)
        return b.end()

    def _centred(self, b):
        """z = sat((x << 8) - rs(x0, 8)) = sat(rs(xs - x0 - 1, 8)) from the prologue's xs."""
        for j in range(self.n):
            b.mac(self.xs[j], self.one)
            b.mac(self.x0[j], self.one, neg=True)
            b.sto(self.z[j], MEAN_X.frac_bits - Z.frac_bits, sat=True, bias=True)

    def _project(self, b, uh):
        for j in range(self.n):
            b.mac(self.z[j], uh[j])
        b.sto(self.s, U_HAT.frac_bits, sat=True)

    def _predict(self):
        b, n = _Builder(self), self.n
        self._centred(b)
        b.mac(self.b0, self.one)
        b.sto(self.yl, MEAN_Y.frac_bits - Y_LOCAL.frac_bits, sat=True)
        for r in range(n):
            self._project(b, self.uh[r])
            b.mac(self.yl, self.const(BETA.frac_bits))
            b.mac(self.beta[r], self.s)
            b.sto(self.yl, BETA.frac_bits, sat=True)
            if r + 1 < n:
                for j in range(n):
                    b.minus_product(self.z[j], self.s, self.p[r][j], P.frac_bits)
        b.mac(self.w, self.yl, op=Op.MACN)
        return b.end()

    def _update(self):
        b, n = _Builder(self), self.n
        # W <- sat(W - rs(g W) + w); a = w / W
        b.mac(self.W, self.const(FORGET.frac_bits))
        b.mac(self.g, self.W, neg=True)
        b.mac(self.w, self.const(FORGET.frac_bits + W_SUM.frac_bits - KERNEL_W.frac_bits))
        b.sto(self.W, FORGET.frac_bits, sat=True, bias=True)
        b.div(Unit.RATE, self.a, self.w, self.W)
        for j in range(n):
            b.mean_step(self.x0[j], self.xs[j])
        b.mean_step(self.b0, self.ys)
        self._centred(b)
        b.mac(self.ys, self.one)
        b.mac(self.b0, self.one, neg=True)
        b.sto(self.res, MEAN_Y.frac_bits - RES.frac_bits, sat=True, bias=True)
        zr = Z.frac_bits + RES.frac_bits - U.frac_bits
        s_shift = 2 * S.frac_bits - SS.frac_bits
        for r in range(n):
            for j in range(n):
                b.mac(self.z[j], self.res)
                b.sto(self.t_u[j], zr, sat=True)
            for j in range(n):
                b.mean_step(self.u[r][j], self.t_u[j])
            for j in range(n):
                b.mac(self.u[r][j], self.u[r][j])
            b.sqrt(self.norm)
            for j in range(n):
                b.div(Unit.U_HAT, self.uh[r][j], self.u[r][j], self.norm)
            self._project(b, self.uh[r])
            b.mac(self.s, self.s)
            b.sto(self.t_ss, s_shift, sat=True)
            b.mac(self.s, self.res)
            b.sto(self.t_sr, s_shift, sat=True)
            for j in range(n):
                b.mac(self.z[j], self.s)
                b.sto(self.t_sz[j], s_shift, sat=True)
            b.mean_step(self.ss[r], self.t_ss)
            b.mean_step(self.sr[r], self.t_sr)
            for j in range(n):
                b.mean_step(self.sz[r][j], self.t_sz[j])
            b.div(Unit.BETA, self.beta[r], self.sr[r], self.ss[r])
            for j in range(n):
                b.div(Unit.BETA, self.p[r][j], self.sz[r][j], self.ss[r])
            for j in range(n):
                b.minus_product(self.z[j], self.s, self.p[r][j], P.frac_bits)
            b.minus_product(self.res, self.s, self.beta[r], BETA.frac_bits)
        # g <- g - rs(k_tau (g - g_final))
        b.mac(self.g, self.one)
        b.mac(self.g_final, self.one, neg=True)
        b.sto(self.gd)
        b.minus_product(self.g, self.k_tau, self.gd, TAU_C.frac_bits, fmt_sat=False)
        return b.end()

    def _create(self):
        """A new field's words: centre x, g = 1 - init_lambda, x0 = x, w = 1.0, the rest 0."""
        b, n = _Builder(self), self.n
        for j in range(n):
            b.mac(self.x[j], self.one)
            b.sto(self.c[j])
            b.mac(self.xs[j], self.one)
            b.sto(self.x0[j])
        b.mac(self.g_init, self.one)
        b.sto(self.g)
        b.mac(self.w_new, self.one)
        b.sto(self.w)
        zero = [self.W, self.b0, *sum(self.u, []), *self.ss, *self.sr, *sum(self.sz, []),
                *sum(self.uh, []), *self.beta, *sum(self.p, [])]
        for r in zero:
            b.sto(r)
        return b.end()


def _flat(v) -> list:
    """A Reg, a code or nested lists of them, flattened (row by row)."""
    if isinstance(v, (list, tuple)):
        return [x for item in v for x in _flat(item)]
    return [v]


class Machine:
    """The program's state, for :func:`execute`: memories, accumulators, table outputs."""

    def __init__(self, prog: Program):
        self.prog = prog
        self.fields: list[list[int]] = []
        self.glob = list(prog.global_init)
        self.special = [0] * prog.special_slots
        self.acc = 0
        self.num = 0
        self.w_cap = 0
        self.refused = 0


_TABLE = [int(v) for v in kernel_table()]


def _rs(v: int, k: int) -> int:
    return (v + (1 << (k - 1))) >> k if k > 0 else v


def execute(mach: Machine, routine: str, field: int) -> None:
    """Run one routine on field ``field`` of ``mach`` (the datapath's semantics)."""
    prog = mach.prog

    def get(r: Reg) -> int:
        if r.region == Region.FIELD:
            return mach.fields[field][r.slot]
        if r.region == Region.GLOBAL:
            return mach.glob[r.slot]
        return mach.special[r.slot]

    def put(r: Reg, v: int, sat: bool):
        if sat:
            v = min(max(v, r.fmt.min_int), r.fmt.max_int)
        elif not r.fmt.min_int <= v <= r.fmt.max_int:
            raise AssertionError(f"{routine}: {r.name} = {v} outside {r.fmt.describe()}")
        if r.region == Region.FIELD:
            mach.fields[field][r.slot] = v
        else:
            mach.glob[r.slot] = v

    for ins in prog.routines[routine]:
        if ins.op == Op.MAC:
            mach.acc += (-1 if ins.neg else 1) * get(ins.a) * get(ins.b)
        elif ins.op == Op.MACN:
            mach.num += get(ins.a) * get(ins.b)
        elif ins.op == Op.STO:
            v = _rs(mach.acc - ins.bias, ins.shift)
            put(ins.d, v, ins.sat)
            if ins.cap:
                mach.w_cap = min(max(v, ins.d.fmt.min_int), ins.d.fmt.max_int)
            mach.acc = 0
        elif ins.op == Op.DIV:
            num, den, out = DIVISIONS[ins.unit]
            put(ins.d, divide(get(ins.a), num.frac_bits, get(ins.b), den.frac_bits, out), False)
        elif ins.op == Op.SQRT:
            put(ins.d, isqrt_round(mach.acc), False)
            mach.acc = 0
        elif ins.op == Op.TAB:
            q = get(ins.a)
            i = q >> KERNEL_FRAC_BITS
            mach.special[prog.e0.slot] = _TABLE[i]
            mach.special[prog.de.slot] = _TABLE[i] - _TABLE[i + 1]
            mach.special[prog.f.slot] = q & ((1 << KERNEL_FRAC_BITS) - 1)


def command(mach: Machine, op: str, x: list[int], y: int = 0) -> int:
    """One command as the sequencer runs it (predict, or update returning the prediction
    before it): the kernel and prediction field by field, the final division, then the
    update of every field taking part and the new field.  Returns the Y code."""
    prog, codes = mach.prog, mach.prog.codes
    mach.special[:prog.n] = list(x)
    mach.special[prog.y.slot] = y
    mach.num = den = 0
    execute(mach, "prologue", 0)
    active, gen = [], False
    for k in range(len(mach.fields)):
        execute(mach, "kernel", k)
        if mach.w_cap > codes.w_cutoff:
            active.append(k)
            den += mach.w_cap
            execute(mach, "predict", k)
        gen |= mach.w_cap > codes.w_gen
    out = divide(mach.num, KERNEL_W.frac_bits + Y_LOCAL.frac_bits, den, KERNEL_W.frac_bits, Y)
    if op == "update":
        for k in active:
            execute(mach, "update", k)
        if not gen:
            if len(mach.fields) < prog.config.max_fields:
                mach.fields.append([0] * prog.field_slots)
                execute(mach, "create", len(mach.fields) - 1)
                execute(mach, "update", len(mach.fields) - 1)
            else:
                mach.refused += 1
    return out
