"""The LWPR core's datapath: a ten-stage pipeline that executes :mod:`.program`'s routines.

Stages (numbered as :mod:`.program` numbers them): 0 fetch (the program ROM's address,
then its word, registered: one clock more); 1 the instruction registered, the field and
global memories' addresses (two read ports each); 2 the memories' words, the operands selected (the special operands from
registers); 3 the operands registered, the kernel table's address; 4-7 the signed tiled
``width x width`` product (:class:`gaitcore.hdl.hexapod.multiplier.TiledMultiplier`, 4
clocks, every level registered; the table's words registered in 4); 7 the exact
accumulator, a store's rounding constant added to it; 8 the store's shift; 9 its
saturation and the write, the divisions and the square root.  Every path starts at a
register or a block RAM's output and crosses at most one wide carry chain or one product.
A division or a root holds the whole pipeline in stage 9 until its unit answers, and a
clock more (the hold is a register).  The
program keeps a value's readers ``STORE_DISTANCE`` (9) instructions behind its store
(:mod:`.program`), so the pipeline has no interlocks.
"""

from __future__ import annotations

from types import SimpleNamespace

from amaranth.hdl import Cat, EnableInserter, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, memory, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.fixedpoint import ceil_log2
from gaitcore.golden.isqrt import IsqrtConfig
from gaitcore.golden.lwpr_bittrue import ACC_NUM, KERNEL_FRAC_BITS, KERNEL_W, X, Y, kernel_table

from ..divider import Divider
from ..fixed import shape
from ..hexapod.multiplier import TiledMultiplier
from ..isqrt import Isqrt
from .program import (ACCUMULATE_STAGE, DIVISIONS, OPERAND_STAGE, PRODUCT_CLOCKS,
                      STORE_STAGE, Op, Program, Region)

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
    peek : In(1)
        The read-out port asks for the field memory word at ``peek_addr``
        (``Cat(slot, field)``).
    peek_addr : In(range(max_fields << field bits))
    peek_taken : Out(1)
        This clock the second read port reads ``peek_addr`` instead of the instruction's
        operand b: it does when the instruction in stage 1 reads no operand b from the
        field memory (a NOP or END: always when no routine runs), so the routines see
        nothing of it.
    peek_data : Out(width)
        The word, the clock after ``peek_taken`` (hold it then: the port reads on).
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
            "peek": In(1),
            "peek_addr": In(range(max_fields << ceil_log2(program.field_slots))),
            "peek_taken": Out(1),
            "peek_data": Out(signed(program.width)),
        })

    def elaborate(self, platform):
        m = Module()
        prog = self._prog
        dw = prog.width
        s = SimpleNamespace(prog=prog, dw=dw, layout=instr_layout(prog),
                            shifts=sorted({i.shift for i in prog.code}),
                            sats=_sat_formats(prog), fsb=ceil_log2(prog.field_slots),
                            acc_w=2 * dw + 4, freeze=Signal(), run=Signal())
        m.d.comb += s.run.eq(~s.freeze)
        self._memories(m, s)
        self._units(m, s)
        self._fetch(m, s)
        self._read(m, s)
        self._operands(m, s)
        self._product(m, s)
        self._accumulate(m, s)
        self._store(m, s)
        return m

    # --- the parts, in pipeline order -------------------------------------------------
    def _memories(self, m, s):
        """The program ROM, the field and global memories, the kernel table."""
        prog = s.prog
        m.submodules.rom = rom = memory.Memory(shape=s.layout, depth=len(prog.code),
                                               init=_encode(prog))
        s.rom_rd = rom.read_port()
        m.submodules.fields = fmem = memory.Memory(shape=signed(s.dw),
                                                   depth=self._max_fields << s.fsb, init=[])
        m.submodules.globals = gmem = memory.Memory(shape=signed(s.dw),
                                                    depth=prog.global_slots,
                                                    init=prog.global_init)
        s.f_rd = [fmem.read_port() for _ in range(2)]
        s.g_rd = [gmem.read_port() for _ in range(2)]
        s.f_wr, s.g_wr = fmem.write_port(), gmem.write_port()
        table = kernel_table()
        entry = data.StructLayout({"e0": shape(KERNEL_W), "de": prog.de.fmt.width})
        m.submodules.table = tmem = memory.Memory(
            shape=entry, depth=len(table) - 1,
            init=[{"e0": int(table[i]), "de": int(table[i] - table[i + 1])}
                  for i in range(len(table) - 1)])
        s.t_rd = tmem.read_port()

    def _units(self, m, s):
        """The dividers (one per division format) and the square root."""
        prog = s.prog
        s.divs = {}
        for unit, (num, den, out) in DIVISIONS.items():
            s.divs[unit] = Divider(num, den, out)
            m.submodules[f"div_{unit.name.lower()}"] = s.divs[unit]
        if 2 * (prog.u[0][0].fmt.width - 1) + ceil_log2(prog.n) > SQRT_WIDTH:
            raise ValueError(f"n_in = {prog.n}: u . u exceeds the root's {SQRT_WIDTH} bits")
        m.submodules.sqrt = s.root = Isqrt(IsqrtConfig(SQRT_WIDTH), arch="iterative")

    def _fetch(self, m, s):
        """Stages 0-1: the program counter, the ROM's word (``s.ir[0]``, a clock before
        stage 1), the instruction registered and its copies down the pipeline (``s.ir[k]``
        the instruction in stage k), all held while frozen."""
        rom_rd, run = s.rom_rd, s.run
        pc = Signal(range(len(s.prog.code)))
        fetching = Signal()
        ir1_valid = Signal()
        s.ir = [Signal(s.layout, name=f"ir{k}") for k in range(STORE_STAGE + 1)]
        ir0 = s.ir[0]            # the ROM's word (a block RAM's output): registered first
        m.d.comb += [rom_rd.addr.eq(pc), rom_rd.en.eq(run),
                     ir0.eq(Mux(ir1_valid, rom_rd.data.as_value(), 0))]
        with m.If(self.start):
            m.d.sync += [pc.eq(self.entry), fetching.eq(1), ir1_valid.eq(0)]
        with m.Elif(run):
            m.d.sync += ir1_valid.eq(fetching & (ir0.op != Op.END))
            with m.If(fetching):
                m.d.sync += pc.eq(pc + 1)
            with m.If(ir0.op == Op.END):
                m.d.sync += fetching.eq(0)
        with m.If(run):
            m.d.sync += [s.ir[k].eq(s.ir[k - 1]) for k in range(1, STORE_STAGE + 1)]

    def _read(self, m, s):
        """Stage 1: the memories' addresses from the instruction's operand slots."""
        ir1 = s.ir[1]
        for port, slot in zip(s.f_rd, (ir1.a_slot, ir1.b_slot)):
            m.d.comb += [port.addr.eq(self._field_addr(s, slot)), port.en.eq(s.run)]
        # The read-out port borrows the second read port in a clock whose stage-1
        # instruction is a NOP or END (its operand b is read by nothing); the word, in
        # the port's data register the clock after, is overwritten at the next read.
        port = s.f_rd[1]
        m.d.comb += [self.peek_taken.eq(self.peek & s.run
                                        & ((ir1.op == Op.NOP) | (ir1.op == Op.END))),
                     self.peek_data.eq(port.data)]
        with m.If(self.peek_taken):
            m.d.comb += port.addr.eq(self.peek_addr)
        for port, slot in zip(s.g_rd, (ir1.a_slot, ir1.b_slot)):
            m.d.comb += [port.addr.eq(slot), port.en.eq(s.run)]

    def _field_addr(self, s, slot):
        return Cat(slot[:s.fsb], self.field)

    def _operands(self, m, s):
        """Stage 2: each operand selected from its memory's word or a special register,
        registered (``s.op_a``, ``s.op_b``, stage 3).  Stages 3-4: the kernel table read
        at ``op_a``'s index, its words and ``op_a``'s fraction registered (the special
        operands E0, DE, F)."""
        prog, ir1, ir3 = s.prog, s.ir[1], s.ir[OPERAND_STAGE]
        e0_reg = Signal(shape(KERNEL_W))
        de_reg = Signal(prog.de.fmt.width)
        f_reg = Signal(prog.f.fmt.width)
        special = [self.x[j] for j in range(prog.n)] + [self.y, e0_reg, de_reg, f_reg]
        s.op_a = Signal(signed(s.dw), name="op_a")
        s.op_b = Signal(signed(s.dw), name="op_b")
        for k, (region, slot, op) in enumerate(((ir1.a_region, s.ir[2].a_slot, s.op_a),
                                                (ir1.b_region, s.ir[2].b_slot, s.op_b))):
            spec = Signal(signed(s.dw), name=f"spec_{'ab'[k]}")
            with m.Switch(slot):
                for i, sig in enumerate(special):
                    with m.Case(i):
                        m.d.comb += spec.eq(sig)
            # The operand's region decoded a clock early, one-hot, in registers that
            # follow ir1 into ir2 as the instruction does (ir2's own region field, ir2
            # resetting to region 0, FIELD): the select of the memory words (block RAM
            # outputs, the field memory's through a mux Yosys' memory mapping puts after
            # it) is then one AND-OR level, not a decode of ir2's region bits (timing).
            ab = "ab"[k]
            sel_f = Signal(init=1, name=f"sel_field_{ab}")
            sel_g = Signal(name=f"sel_global_{ab}")
            sel_s = Signal(name=f"sel_special_{ab}")
            with m.If(s.run):
                m.d.sync += [sel_f.eq(region == Region.FIELD),
                             sel_g.eq(region == Region.GLOBAL),
                             sel_s.eq((region != Region.FIELD) & (region != Region.GLOBAL))]
            v = (Mux(sel_f, s.f_rd[k].data, 0) | Mux(sel_g, s.g_rd[k].data, 0)
                 | Mux(sel_s, spec, 0))
            with m.If(s.run):
                m.d.sync += op.eq(v)
        t_rd = s.t_rd
        m.d.comb += [t_rd.addr.eq(s.op_a >> KERNEL_FRAC_BITS),
                     t_rd.en.eq(s.run & (ir3.op == Op.TAB))]
        with m.If(s.run & (ir3.op == Op.TAB)):
            m.d.sync += f_reg.eq(s.op_a[:KERNEL_FRAC_BITS])
        with m.If(s.run & (s.ir[OPERAND_STAGE + 1].op == Op.TAB)):
            m.d.sync += [e0_reg.eq(t_rd.data.e0), de_reg.eq(t_rd.data.de)]

    def _product(self, m, s):
        """Stages 3-7: ``prod = op_a op_b`` on the tiled multiplier (held while frozen);
        the operands carried beside it to the store stage for the dividers."""
        mul = TiledMultiplier(s.dw, signed=True)
        if mul.latency != PRODUCT_CLOCKS:
            raise AssertionError(f"the program schedules {PRODUCT_CLOCKS} clocks a product, "
                                 f"the multiplier takes {mul.latency}")
        m.submodules.mul = EnableInserter(s.run)(mul)
        m.d.comb += [mul.a.eq(s.op_a), mul.b.eq(s.op_b)]
        s.prod = mul.p
        a, b = s.op_a, s.op_b
        for k in range(OPERAND_STAGE + 1, STORE_STAGE + 1):
            a_k, b_k = Signal(signed(s.dw), name=f"a{k}"), Signal(signed(s.dw), name=f"b{k}")
            with m.If(s.run):
                m.d.sync += [a_k.eq(a), b_k.eq(b)]
            a, b = a_k, b_k
        s.div_a, s.div_b = a, b

    def _accumulate(self, m, s):
        """Stage 7: the exact accumulator and the prediction's numerator; a store (or a
        root) takes the accumulator plus its rounding constant (``2**(shift-1) - bias``,
        registered a stage ahead) into ``s.rnd`` and clears it."""
        ir_pre, ir = s.ir[ACCUMULATE_STAGE - 1], s.ir[ACCUMULATE_STAGE]
        acc = Signal(signed(s.acc_w))
        num = Signal(shape(ACC_NUM))
        half = Signal(signed(max(s.shifts) + 1))
        s.acc = acc
        s.rnd = Signal(signed(s.acc_w + 1))
        m.d.comb += self.num.eq(num)
        with m.If(self.clear):
            m.d.sync += num.eq(0)
        with m.If(s.run):
            with m.Switch(ir_pre.shift):
                for k, sh in enumerate(s.shifts):
                    with m.Case(k):
                        m.d.sync += half.eq((1 << (sh - 1) if sh else 0) - ir_pre.bias)
            with m.Switch(ir.op):
                with m.Case(Op.MAC):
                    m.d.sync += acc.eq(Mux(ir.neg, acc - s.prod, acc + s.prod))
                with m.Case(Op.MACN):
                    m.d.sync += num.eq(num + s.prod)
                with m.Case(Op.STO, Op.SQRT):
                    m.d.sync += [s.rnd.eq(acc + half), acc.eq(0)]

    def _store(self, m, s):
        """Stages 7-9: the store's rails for its shift (registered in 7), its shift (round
        half up: the constant is in) and the rails' comparisons on the unshifted sum
        (``rs(v) > max`` iff ``v >= (max + 1) << shift``, registered in 8), the saturated
        word and the write (9); the divisions and the root, issued once, the pipeline
        frozen until the answer."""
        ir7, ir8, ir = s.ir[ACCUMULATE_STAGE], s.ir[STORE_STAGE - 1], s.ir[STORE_STAGE]
        dw, w = s.dw, s.acc_w + 1
        combos = sorted({(s.sats.index(i.d.fmt) + 1, s.shifts.index(i.shift))
                         for i in s.prog.code if i.op == Op.STO and i.sat})
        hi_lim, lo_lim = Signal(signed(w + 1), name="hi_lim"), Signal(signed(w + 1),
                                                                      name="lo_lim")
        sat_en, rail_hi, rail_lo = Signal(), Signal(signed(dw)), Signal(signed(dw))
        with m.If(s.run):
            m.d.sync += [sat_en.eq(0), hi_lim.eq(0), lo_lim.eq(0)]
            with m.Switch(Cat(ir7.shift, ir7.sat)):
                for k, sh in combos:
                    fmt = s.sats[k - 1]
                    with m.Case(sh | (k << len(ir7.shift))):
                        m.d.sync += [sat_en.eq(1),
                                     hi_lim.eq((fmt.max_int + 1) << s.shifts[sh]),
                                     lo_lim.eq(fmt.min_int << s.shifts[sh])]
        shifted = Signal(signed(w))
        over, under = Signal(), Signal()
        with m.If(s.run):
            m.d.sync += [over.eq(sat_en & (s.rnd >= hi_lim)),
                         under.eq(sat_en & (s.rnd < lo_lim))]
            with m.Switch(ir8.shift):
                for k, sh in enumerate(s.shifts):
                    with m.Case(k):
                        m.d.sync += shifted.eq(s.rnd >> sh)
            with m.Switch(ir8.sat):
                for k, fmt in enumerate(s.sats):
                    with m.Case(k + 1):
                        m.d.sync += [rail_hi.eq(fmt.max_int), rail_lo.eq(fmt.min_int)]
        stored = Signal(signed(dw))
        m.d.comb += stored.eq(Mux(over, rail_hi, Mux(under, rail_lo, shifted[:dw].as_signed())))

        # The freeze is a register (it enables every pipeline register and block RAM):
        # set as a division or root enters stage 9, cleared the clock its unit answers,
        # the pipeline moving on the clock after (one clock more a unit operation).
        issued = Signal()
        unit_done = Signal()
        unit_q = Signal(signed(dw))
        waiting = Signal()
        with m.If(s.run):
            m.d.sync += waiting.eq((ir8.op == Op.DIV) | (ir8.op == Op.SQRT))
        with m.Elif(unit_done):
            m.d.sync += waiting.eq(0)
        is_div = waiting & (ir.op == Op.DIV)
        is_sqrt = waiting & (ir.op == Op.SQRT)
        for unit, div in s.divs.items():
            sel = is_div & (ir.unit == unit)
            m.d.comb += [div.i.valid.eq(sel & ~issued), div.i.payload.num.eq(s.div_a),
                         div.i.payload.den.eq(s.div_b), div.o.ready.eq(1)]
            with m.If(sel & div.o.valid):
                m.d.comb += [unit_done.eq(1), unit_q.eq(div.o.payload.q)]
        root = s.root
        m.d.comb += [root.i.valid.eq(is_sqrt & ~issued),
                     root.i.payload.x.eq(shifted[:SQRT_WIDTH]), root.o.ready.eq(1)]
        with m.If(is_sqrt & root.o.valid):
            m.d.comb += [unit_done.eq(1), unit_q.eq(root.o.payload.r)]
        m.d.comb += [s.freeze.eq(waiting), self.done.eq(ir.op == Op.END)]
        with m.If((is_div | is_sqrt) & ~issued):
            m.d.sync += issued.eq(1)
        with m.If(unit_done):
            m.d.sync += issued.eq(0)

        # A unit's answer is written from a register on the clock after (the pipeline's
        # hold lasts that clock): no path from the units' valid to the memories' enables.
        unit_wr = Signal()
        unit_word = Signal(signed(dw))
        m.d.sync += unit_wr.eq(unit_done)
        with m.If(unit_done):
            m.d.sync += unit_word.eq(unit_q)
        write = Signal()
        value = Signal(signed(dw))
        with m.Switch(ir.op):
            with m.Case(Op.STO):
                m.d.comb += [write.eq(1), value.eq(stored)]
                with m.If(ir.cap):
                    m.d.sync += self.w.eq(stored)
            with m.Case(Op.DIV, Op.SQRT):
                m.d.comb += [write.eq(unit_wr), value.eq(unit_word)]
        m.d.comb += [
            s.f_wr.addr.eq(self._field_addr(s, ir.d_slot)), s.f_wr.data.eq(value),
            s.f_wr.en.eq(write & (ir.d_region == Region.FIELD)),
            s.g_wr.addr.eq(ir.d_slot), s.g_wr.data.eq(value),
            s.g_wr.en.eq(write & (ir.d_region == Region.GLOBAL)),
        ]
