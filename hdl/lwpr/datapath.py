"""The LWPR core's datapath: a four-stage pipeline that executes :mod:`.program`'s routines.

Stages: fetch (the program ROM), read (the field and global memories, two read ports
each), operate (the ``width x width`` signed product registered; the kernel table read;
the divider's operands latched), store (the exact accumulator, the stores' rounding and
saturation, the divisions and the square root).  A division or a root holds the whole
pipeline in the store stage until its unit answers.  The program itself keeps a value's
readers three instructions behind its store (:mod:`.program`), so the pipeline has no
interlocks.
"""

from __future__ import annotations

from amaranth.hdl import Cat, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, memory, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.fixedpoint import ceil_log2
from gaitcore.golden.isqrt import IsqrtConfig
from gaitcore.golden.lwpr_bittrue import ACC_NUM, KERNEL_FRAC_BITS, KERNEL_W, X, Y, kernel_table

from ..divider import Divider
from ..fixed import saturate, shape
from ..isqrt import Isqrt
from .program import DIVISIONS, Op, Program, Region

__all__ = ["Datapath", "instr_layout"]

#: Radicand width of the square root: u . u of n_in U words (checked in Datapath).
SQRT_WIDTH = 60


def instr_layout(prog: Program) -> data.StructLayout:
    """One microinstruction: the operation, operands, destination and store controls."""
    sb = max(ceil_log2(max(prog.field_slots, prog.global_slots, prog.special_slots)), 1)
    shifts = sorted({i.shift for i in prog.code})
    sats = _sat_formats(prog)
    return data.StructLayout({
        "op": unsigned(3), "a_region": unsigned(2), "a_slot": unsigned(sb),
        "b_region": unsigned(2), "b_slot": unsigned(sb), "d_region": unsigned(2),
        "d_slot": unsigned(sb), "neg": unsigned(1), "shift": unsigned(ceil_log2(len(shifts) + 1)),
        "bias": unsigned(1), "sat": unsigned(ceil_log2(len(sats) + 1)), "cap": unsigned(1),
        "unit": unsigned(2)})


def _sat_formats(prog: Program) -> list:
    fmts = []
    for i in prog.code:
        if i.op == Op.STO and i.sat and i.d.fmt not in fmts:
            fmts.append(i.d.fmt)
    return fmts


def _encode(prog: Program) -> list[dict]:
    shifts = sorted({i.shift for i in prog.code})
    sats = _sat_formats(prog)
    rows = []
    for i in prog.code:
        row = {"op": int(i.op), "neg": int(i.neg), "bias": int(i.bias), "cap": int(i.cap),
               "unit": int(i.unit), "shift": shifts.index(i.shift),
               "sat": sats.index(i.d.fmt) + 1 if i.op == Op.STO and i.sat else 0}
        for key in ("a", "b", "d"):
            r = getattr(i, key)
            row[f"{key}_region"] = int(r.region) if r else 0
            row[f"{key}_slot"] = r.slot if r else 0
        rows.append(row)
    return rows


class Datapath(wiring.Component):
    """Executes one routine of ``program`` on one field per ``start``.

    Parameters
    ----------
    program : Program
    max_fields : int
        Fields the field memory holds.

    Members
    -------
    start : In(1)
        Begin the routine at ``entry`` (the pipeline must be idle: after ``done``).
    entry : In(range(len(program.code)))
    field : In(range(max_fields))
        The field the routine's field words belong to; held until ``done``.
    x, y : In
        The command's input and target codes (special operands).
    clear : In(1)
        Zero the prediction's numerator.
    done : Out(1)
        One clock: the routine's last instruction has completed.
    w : Out(KERNEL_W)
        The activation the kernel routine stored last.
    num : Out(ACC_NUM)
        The prediction's numerator, ``sum w y_k`` (exact).
    """

    def __init__(self, program: Program, max_fields: int):
        self._prog = program
        self._max_fields = max_fields
        n = program.n
        super().__init__({
            "start": In(1), "entry": In(range(len(program.code))),
            "field": In(range(max_fields)),
            "x": In(data.ArrayLayout(shape(X), n)), "y": In(shape(Y)), "clear": In(1),
            "done": Out(1), "w": Out(shape(KERNEL_W)), "num": Out(shape(ACC_NUM)),
        })

    def elaborate(self, platform):
        m = Module()
        prog = self._prog
        dw = prog.width
        layout = instr_layout(prog)
        shifts = sorted({i.shift for i in prog.code})
        sats = _sat_formats(prog)
        fsb = ceil_log2(prog.field_slots)
        acc_w = 2 * dw + 4

        # --- submodules: program, memories, table, dividers, root
        m.submodules.rom = rom = memory.Memory(shape=layout, depth=len(prog.code),
                                               init=_encode(prog))
        rom_rd = rom.read_port()
        m.submodules.fields = fmem = memory.Memory(shape=signed(dw),
                                                   depth=self._max_fields << fsb, init=[])
        m.submodules.globals = gmem = memory.Memory(shape=signed(dw), depth=prog.global_slots,
                                                    init=prog.global_init)
        f_rd = [fmem.read_port() for _ in range(2)]
        g_rd = [gmem.read_port() for _ in range(2)]
        f_wr, g_wr = fmem.write_port(), gmem.write_port()
        table = kernel_table()
        entry = data.StructLayout({"e0": shape(KERNEL_W), "de": prog.de.fmt.width})
        m.submodules.table = tmem = memory.Memory(
            shape=entry, depth=len(table) - 1,
            init=[{"e0": int(table[i]), "de": int(table[i] - table[i + 1])}
                  for i in range(len(table) - 1)])
        t_rd = tmem.read_port()
        divs = {}
        for unit, (num, den, out) in DIVISIONS.items():
            divs[unit] = Divider(num, den, out)
            m.submodules[f"div_{unit.name.lower()}"] = divs[unit]
        if 2 * (prog.u[0][0].fmt.width - 1) + ceil_log2(prog.n) > SQRT_WIDTH:
            raise ValueError(f"n_in = {prog.n}: u . u exceeds the root's {SQRT_WIDTH} bits")
        m.submodules.sqrt = root = Isqrt(IsqrtConfig(SQRT_WIDTH), arch="iterative")

        # --- pipeline registers
        pc = Signal(range(len(prog.code)))
        fetching = Signal()
        ir1_valid = Signal()
        ir1 = Signal(layout)
        ir2 = Signal(layout)
        ir3 = Signal(layout)
        freeze = Signal()
        issued = Signal()
        unit_done = Signal()
        unit_q = Signal(signed(dw))

        m.d.comb += [rom_rd.addr.eq(pc), rom_rd.en.eq(~freeze),
                     ir1.eq(Mux(ir1_valid, rom_rd.data.as_value(), 0))]
        with m.If(self.start):
            m.d.sync += [pc.eq(self.entry), fetching.eq(1), ir1_valid.eq(0)]
        with m.Elif(~freeze):
            m.d.sync += ir1_valid.eq(fetching & (ir1.op != Op.END))
            with m.If(fetching):
                m.d.sync += pc.eq(pc + 1)
            with m.If(ir1.op == Op.END):
                m.d.sync += fetching.eq(0)
        with m.If(~freeze):
            m.d.sync += [ir2.eq(ir1), ir3.eq(ir2)]

        # --- read: addresses from stage 1
        def addr_f(slot):
            return Cat(slot[:fsb], self.field)
        for port, slot in zip(f_rd, (ir1.a_slot, ir1.b_slot)):
            m.d.comb += [port.addr.eq(addr_f(slot)), port.en.eq(~freeze)]
        for port, slot in zip(g_rd, (ir1.a_slot, ir1.b_slot)):
            m.d.comb += [port.addr.eq(slot), port.en.eq(~freeze)]

        # --- operate: operands in stage 2
        f_reg = Signal(prog.f.fmt.width)
        special = [self.x[j] for j in range(prog.n)] + [self.y, t_rd.data.e0, t_rd.data.de,
                                                        f_reg]

        def operand(region, slot, k, name):
            v = Signal(signed(dw), name=name)
            with m.Switch(region):
                with m.Case(Region.FIELD):
                    m.d.comb += v.eq(f_rd[k].data)
                with m.Case(Region.GLOBAL):
                    m.d.comb += v.eq(g_rd[k].data)
                with m.Default():
                    with m.Switch(slot):
                        for s, sig in enumerate(special):
                            with m.Case(s):
                                m.d.comb += v.eq(sig)
            return v
        op_a = operand(ir2.a_region, ir2.a_slot, 0, "op_a")
        op_b = operand(ir2.b_region, ir2.b_slot, 1, "op_b")
        prod = Signal(signed(2 * dw))
        a3 = Signal(signed(dw))
        b3 = Signal(signed(dw))
        m.d.comb += [t_rd.addr.eq(op_a >> KERNEL_FRAC_BITS),
                     t_rd.en.eq(~freeze & (ir2.op == Op.TAB))]
        with m.If(~freeze):
            m.d.sync += [prod.eq(op_a * op_b), a3.eq(op_a), b3.eq(op_b)]
            with m.If(ir2.op == Op.TAB):
                m.d.sync += f_reg.eq(op_a[:KERNEL_FRAC_BITS])

        # --- store stage
        acc = Signal(signed(acc_w))
        num = Signal(shape(ACC_NUM))
        m.d.comb += [self.num.eq(num), self.done.eq(ir3.op == Op.END)]
        with m.If(self.clear):
            m.d.sync += num.eq(0)

        # divisions and the root: issued once, the pipeline held until the answer
        is_div = ir3.op == Op.DIV
        is_sqrt = ir3.op == Op.SQRT
        for unit, div in divs.items():
            num_f, den_f, _ = DIVISIONS[unit]
            sel = is_div & (ir3.unit == unit)
            m.d.comb += [div.i.valid.eq(sel & ~issued), div.i.payload.num.eq(a3),
                         div.i.payload.den.eq(b3), div.o.ready.eq(1)]
            with m.If(sel & div.o.valid):
                m.d.comb += [unit_done.eq(1), unit_q.eq(div.o.payload.q)]
        m.d.comb += [root.i.valid.eq(is_sqrt & ~issued), root.i.payload.x.eq(acc[:SQRT_WIDTH]),
                     root.o.ready.eq(1)]
        with m.If(is_sqrt & root.o.valid):
            m.d.comb += [unit_done.eq(1), unit_q.eq(root.o.payload.r)]
        m.d.comb += freeze.eq((is_div | is_sqrt) & ~unit_done)
        with m.If((is_div | is_sqrt) & ~issued):
            m.d.sync += issued.eq(1)
        with m.If(unit_done):
            m.d.sync += issued.eq(0)

        # the store's rounding (round half up by the instruction's shift) and saturation
        biased = Signal(signed(acc_w + 1))
        shifted = Signal(signed(acc_w + 1))
        stored = Signal(signed(dw))
        m.d.comb += biased.eq(acc - ir3.bias)
        with m.Switch(ir3.shift):
            for k, sh in enumerate(shifts):
                with m.Case(k):
                    m.d.comb += shifted.eq((biased + (1 << (sh - 1))) >> sh if sh else biased)
        with m.Switch(ir3.sat):
            with m.Case(0):
                m.d.comb += stored.eq(shifted[:dw].as_signed())
            for k, fmt in enumerate(sats):
                with m.Case(k + 1):
                    m.d.comb += stored.eq(saturate(shifted, fmt))

        write = Signal()
        value = Signal(signed(dw))
        with m.Switch(ir3.op):
            with m.Case(Op.MAC):
                m.d.sync += acc.eq(Mux(ir3.neg, acc - prod, acc + prod))
            with m.Case(Op.MACN):
                m.d.sync += num.eq(num + prod)
            with m.Case(Op.STO):
                m.d.comb += [write.eq(1), value.eq(stored)]
                m.d.sync += acc.eq(0)
                with m.If(ir3.cap):
                    m.d.sync += self.w.eq(stored)
            with m.Case(Op.DIV):
                m.d.comb += [write.eq(unit_done), value.eq(unit_q)]
            with m.Case(Op.SQRT):
                m.d.comb += [write.eq(unit_done), value.eq(unit_q)]
                with m.If(unit_done):
                    m.d.sync += acc.eq(0)
        m.d.comb += [
            f_wr.addr.eq(addr_f(ir3.d_slot)), f_wr.data.eq(value),
            f_wr.en.eq(write & (ir3.d_region == Region.FIELD)),
            g_wr.addr.eq(ir3.d_slot), g_wr.data.eq(value),
            g_wr.en.eq(write & (ir3.d_region == Region.GLOBAL)),
        ]
        return m
