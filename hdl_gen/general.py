"""The TS-FIM of a general Takagi-Sugeno system (spec v2): ``docs/numerics.md``, in hardware.

:class:`GeneralTSFIM` is the paper's TS-FIM (§4.2) generalised: k = 1..8 inputs,
a rule list (don't-care, negation, ``and``/``or``, weights), the ``min`` or ``prod`` t-norm,
trapezoids and vertical edges, smooth MFs by table (:class:`hdl_gen.table_mf.TableMF`), one or
more outputs, ``wtaver`` (the fixed divider, or the paper's binary32 one with
``divider="binary32"``) or ``wtsum``. Every constant comes from the plan
(:func:`golden.general.plan.make_general_plan`); the golden model
(``golden.general.model``) computes the same integers independently.

The datapath, between named register cut points (in order):

==========  ================================================================================
cut         what is registered
==========  ================================================================================
in          the inputs x0 .. x{k-1}
mfm         the membership degrees μ_ij and the consequents Z_or (computed from x in parallel)
om          the rule strengths O_r (and Z_or)
wm          the terms of the NUM trees (the products O_r·Z_or) and the O_r of the DEN trees
sum         the roots of the trees, NUM_o and DEN
fp2f        wtaver: the fixed dividers' operands (rounding bias folded in)
d1 ..       wtaver: after step j of the K-step dividers (one K for every output)
div         wtaver: after the last step
out         the outputs vd / vd_<name>
==========  ================================================================================

With ``divider="binary32"`` the quotient's cuts are those of the paper's FP2F → FDiv → F2FP
path (``fp2f_a``, ``fp2f_z<k>``, ``fp2f_l<k>``, ``fp2f_g``, ``fp2f``, ``d1`` .. ``d27``,
``div``, ``f2fp_t``, ``f2fp_h<k>``, ``f2fp_s``, ``f2fp_r``; one level count for every output),
all from :func:`hdl_gen.quotient.quotient_cuts`.

:func:`general_cuts` lists them for a plan; ``arch="oneshot"`` is ``("out",)`` (latency 1),
``arch="pipeline"`` is ``("in", "mfm", "om", "wm", "sum", "out")`` plus, for ``wtaver``, the
cut after the middle step of the dividers (:func:`general_presets`; ``d13`` for binary32).
These are cuts of the machine's one structure, :mod:`hdl_gen.general_timing`, which has more
(a machine placed for a clock, ``--fmax``, enables some of them; the component's ``cuts``
lists them all).
"""

from __future__ import annotations

import dataclasses

from amaranth.hdl import Module
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.formats import Q, bits_for_range

from .constmul import adder_count
from .general_timing import build_fine, fine_cuts
from .general_view import (HWMF, HWConsequent, HWOutput, HWRule, HWView, _check_divider,
                           _o_max, _out_ranges, general_cuts, general_presets, hardware_view)
from .pipeline import check_stages
from .variants import ARCHS, StagedPipeline

__all__ = ["GeneralTSFIM", "general_signature", "general_cuts", "general_presets", "hardware_view", "HWView",
           "HWMF", "HWRule", "HWOutput", "HWConsequent"]




# -- the component --------------------------------------------------------------------------

def general_signature(view) -> tuple:
    """``(members, output port names)`` of a general TS-FIM's signature: ``in_valid``,
    ``x0 … x{k−1}``, ``out_valid`` and ``vd`` (one output) or ``vd_<name>`` per output, every
    data port in the format ``[sV.N]``."""
    x = Q(1, view.n, True).shape()
    members = {"in_valid": In(1)}
    members.update({f"x{i}": In(x) for i in range(view.k)})
    members["out_valid"] = Out(1)
    out_ports = (("vd",) if len(view.outputs) == 1
                 else tuple(f"vd_{o.name}" for o in view.outputs))
    members.update({p: Out(x) for p in out_ports})
    return members, out_ports


class GeneralTSFIM(StagedPipeline, wiring.Component):
    """TS-FIM of a general Takagi-Sugeno system (``docs/numerics.md``, its cuts docs/general.md
    §3; paper §4.2 generalised).

    ::

        μ_ij = MF_ij(x_i)          ramps sat(rhu(δ·k, g), 0, 2^M); tri/trap = min(rise, fall);
                                   vertical edge = comparison; smooth = table + interpolation
        t    = μ or 2^M − μ        (negated antecedent)
        s_r  = min_j t_j | max_j t_j | t_1·t_2···t_p (prod, exact);  2^M with no antecedent
        O_r  = (s_r·W_r) << shift_r   exact at So bits (W_r a constant multiply; W = 1 for w = 1)
        Z_or = rhu(Σ_i Aq_ori·x_i + Cq_or·2^N, z_shift_o)           (shift-add)
        NUM_o = Σ_{r→o} O_r·Z_or,  DEN_o = Σ_{r→o} O_r              (exact adder trees)
        wtaver: VD_o = sat(rhu(NUM_o·2^N / (DEN_o·2^zf_o)), −2^N, 2^N − 1)   (fixed divider)
                VD_o = F2FP(fl32(fl32(NUM_o·2^−(So+zf_o)) / fl32(DEN_o·2^−So)))  (binary32)
        wtsum:  VD_o = sat(rhu(NUM_o, So + zf_o − N) − D_o, −2^N, 2^N − 1)
        DEN_o = 0: VD_o = MID_o;   every vd is 0 while out_valid is 0

    Parameters
    ----------
    plan : golden.general.plan.GeneralPlan
        The plan of the system (``make_general_plan(system)``).
    arch : str
        ``"oneshot"`` (cuts ``("out",)``, latency 1) or ``"pipeline"``
        (:func:`general_presets`).
    stages : tuple of str or None
        Explicit register cuts, an ordered subset of :func:`general_cuts`; overrides ``arch``.
    divider : str
        The quotient of a ``wtaver`` system: ``"fixed"`` (default) or ``"binary32"`` (the
        paper's FP2F → FDiv → F2FP, :class:`hdl_gen.quotient.QuotientPath`, one per output);
        a ``wtsum`` system takes ``"fixed"`` only (it has no quotient).
    target : str or None
        The device the machine is laid out for: ``"ecp5"`` tiles the multiplier operands for
        its 18 × 18 blocks (:func:`hdl_gen.general_timing.tile_bits`); None (default) or
        ``"xc6v"``: one product each.
    reset : str
        ``"all"`` (default) or ``"control"``: the data registers of the cuts carry no reset,
        the valid strobes and the output register still do (:data:`hdl_gen.pipeline.RESETS`;
        the generator's choice for a design placed for a target clock).
    select : str
        A retunable core (a plan in the formats of ``golden.general.tunable``, its weights and
        consequents in :class:`hdl_gen.regbank.RegisterBank`, ports ``s_axil_*``): ``"bank"``
        (default), each stage reads the bank of the sample's own bank bit; ``"active"``, the
        mutant that reads the active bank for every sample (:data:`hdl_gen.tunable.SELECTS`).
    bank_delay : int
        A retunable core inside a top that accepts a sample this many edges before the core
        does (a Fuzzy-PI's IPM): the sample's bank bit is the bank as it was at the top's
        acceptance (:meth:`hdl_gen.tunable.Params.sample_bit`). Default 0.
    bank_extra : sequence of hdl_gen.regmap.Field
        More fields of the bank after the core's own, read by the top (a Fuzzy-PI's kp, ki,
        vmin, vmax, docs/tunable.md). Default none.
    bank_tail : int
        Edges after the core's output at which the top still reads the bank (the IM: 1);
        they lengthen the bank's ``switch_interval``. Default 0.
    input_copies : bool
        Where the machine spreads its fan-outs (:func:`hdl_gen.general_timing.fans_out`) and
        the cut ``in`` is enabled: every MF and consequent lane reads its own kept copy of the
        input registers (a Fuzzy-PI's TS-FIM, fed by its IPM). Default False: one register per
        input (measured on the TS-FIMM of all rules at ``--fmax 150`` on ECP5, the copies moved
        its placement from 169.4 to 119.8 MHz at one nextpnr seed, whose spread between seeds
        is about 30 MHz; on the Fuzzy-PI they removed its input limit,
        docs/deep_pipeline.md).

    Attributes
    ----------
    in_valid : In(1)
    x0 .. x{k-1} : In(signed(N + 1))
        Raw inputs, ``R = sat(rhu((x − c)/s·2^N))`` (docs/numerics.md §1).
    out_valid : Out(1)
    vd or vd_<name> : Out(signed(N + 1))
        Raw outputs, ``y = c_y + s_y·VD·2^−N``; 0 while ``out_valid`` is 0.

    Notes
    -----
    Latency ``len(stages)``; initiation interval 1. Cost (:attr:`multipliers`,
    :attr:`multiplier_widths`): one ((j−1)M+1) × (M+1) multiplier for antecedent j = 2..p of
    a ``prod`` rule, one (So+1) × width(Z) multiplier per (rule, output) pair whose Z depends
    on an input (a constant Z, a rule without antecedents and the weights are shift-add); the
    slopes and coefficients are shift-add; per output one NUM adder tree, one DEN tree per distinct rule set, one K-step
    non-restoring divider (wtaver) or a shift and a subtraction (wtsum).
    """

    def __init__(self, *, plan, arch="oneshot", stages=None, divider="fixed", target=None,
                 reset="all", select="bank", bank_delay=0, bank_extra=(), bank_tail=0,
                 input_copies=False):
        from .general_timing import laid_out
        from .pipeline import check_reset

        self._plan = plan
        self._reset = check_reset(reset)
        if not isinstance(input_copies, bool):
            raise TypeError(f"input_copies must be a bool, not {input_copies!r}")
        self._input_copies = input_copies
        # target: the device the machine is laid out for (ECP5: its multiplier operands in
        # the 17-bit tiles of hdl_gen.general_timing.tile_bits; the registered multipliers of
        # hdl_gen.dsp); None: no layout choice
        self._view = view = laid_out(hardware_view(plan), target)
        if arch not in ARCHS:
            raise ValueError(f"arch must be one of {', '.join(map(repr, ARCHS))}, "
                             f"not {arch!r}")
        self._divider = _check_divider(view, divider)
        self._presets = general_presets(view, divider)
        # every cut point: the coarse ones and those of the machine placed for a clock
        self._cuts = fine_cuts(view, divider=self._divider)
        self._stages = (self._presets[arch] if stages is None
                        else check_stages(stages, self._cuts))
        members, self._out_ports = general_signature(view)
        # a retunable core (docs/tunable.md): its weights and consequents in a register bank
        # on AXI4-Lite
        from .tunable import attach_bank

        self._bank, self._params = attach_bank(plan, members, len(self._stages), select,
                                               bank_delay, bank_extra, bank_tail)
        super().__init__(members)
        #: the input and output ports, in order
        self.inputs = [getattr(self, f"x{i}") for i in range(view.k)]
        self.outputs = [getattr(self, p) for p in self._out_ports]

    @property
    def plan(self):
        return self._plan

    @property
    def params(self):
        """A retunable core's parameters (:class:`hdl_gen.tunable.Params`), else None."""
        return self._params

    @property
    def regbank(self):
        """A retunable core's :class:`hdl_gen.regbank.RegisterBank`, else None."""
        return self._bank

    @property
    def view(self) -> HWView:
        return self._view

    @property
    def divider(self) -> str:
        """The quotient of the ``wtaver`` outputs: ``"fixed"`` or ``"binary32"``."""
        return self._divider

    @property
    def output_ports(self) -> tuple:
        """Names of the output ports, in output order."""
        return self._out_ports

    @property
    def multipliers(self) -> int:
        """Hardware multipliers: prod-chain multiplies plus the O·Z products with a variable Z."""
        view = self._view
        count = sum(len(r.terms) - 1 for r in view.rules if r.op == "prod" and r.terms)
        if view.tunable is not None:
            # s·W per rule with antecedents (W a field); per consequent Aq_i·x_i per input
            # and O·Z; with --tunable all delta·k per ramp
            return len(GeneralTSFIM.multiplier_widths.fget(self))
        for out in view.outputs:
            count += sum(1 for c in out.consequents
                         if any(c.aq) and view.rules[c.rule].terms)
        return count

    @property
    def multiplier_widths(self) -> tuple:
        """(width a, width b) of every hardware multiplier, as :attr:`multipliers` counts
        them: the prod chains ((j−1)M+1 by M+1 bits), then the O·Z products (O's bits, Z's
        signed bits)."""
        view = self._view
        m = view.m
        out = []
        for r in view.rules:
            if r.op == "prod" and r.terms:
                out += [((j - 1) * m + 1, m + 1) for j in range(2, len(r.terms) + 1)]
        if view.tunable is not None:
            fm = view.tunable
            out += [(r.s_frac + 1 if r.terms else 0, fm.weight_width) for r in view.rules]
            out = [w for w in out if w[0]]
            for o, outp in enumerate(view.outputs):
                rows, _, _ = _out_ranges(view, o)
                for c, (zl, zh, _, _) in zip(outp.consequents, rows):
                    out += [(fm.coef_width, view.n + 1)] * view.k
                    out.append((bits_for_range(0, _o_max(view, c.rule), signed=False),
                                bits_for_range(zl, zh, signed=True)))
            if fm.m is not None:
                # --tunable all: delta·k per ramp side of every MF some rule reads
                used = sorted({(i, j) for r in view.rules for i, j, _ in r.terms})
                out += [(sp.delta.width, fm.k_width) for i, j in used
                        for sp in view.mfs[i][j].ramps if sp.lo != sp.hi]
            return tuple(out)
        for o, outp in enumerate(view.outputs):
            rows, _, _ = _out_ranges(view, o)
            for c, (zl, zh, _, _) in zip(outp.consequents, rows):
                if any(c.aq) and view.rules[c.rule].terms:
                    ob = bits_for_range(0, _o_max(view, c.rule), signed=False)
                    out.append((ob, bits_for_range(zl, zh, signed=True)))
        return tuple(out)

    @property
    def adders(self) -> int:
        """Adders spent on constant products (slopes, weights, coefficients, constant Z)."""
        view = self._view
        count = sum(adder_count(r.k) for mfs in view.mfs for mf in mfs for r in mf.ramps
                    if r.lo != r.hi)
        count += sum(adder_count(r.weight) for r in view.rules if r.weight is not None)
        consts = {(i, a) for out in view.outputs for c in out.consequents
                  for i, a in enumerate(c.aq) if a}
        return count + sum(adder_count(a) for _, a in consts)

    def elaborate(self, platform):
        m = Module()
        if self._bank is not None:
            from .tunable import connect_bank

            connect_bank(m, self, self._bank)
        build_fine(m, self)
        return m
