"""The output function module OFM (paper §4.2.3) and its parts.

    Z_g = rhu(Aq_g·X0 + Bq_g·X1 + Cq_g·2^N, z_shift)         consequents (shift-add)
    a_g = O_g·Z_g                                             WM-g, the only multipliers
    A   = Σ_g a_g,   B = Σ_g O_g                              NM and DM, balanced adder trees
    VD  = F2FP(FDiv(FP2F(A), FP2F(B))),  VD = 0 if B = 0

M = ``plan.o.frac_bits`` and the units of Aq, Bq, Cq (``plan.coef.frac_bits``) carry the plan's
guard bits (none for the paper's controller, docs/numerics.md "Guard bits").

Every width comes from the plan (:class:`golden.plan.TSFIMPlan`), internal nodes included: the
consequent products and sums (``x_products``, ``linear``), the adder-tree nodes (``num_tree``,
``den_tree``, sized from the exact range of the terms they add) and the FP2F inputs.
"""

from __future__ import annotations

from amaranth.hdl import Const, Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.plan import AdderTreePlan, TSFIMPlan, adder_tree_plan

from .constmul import adder_count, as_signed, const_mul
from .float32 import F2FP, FDiv, FP2F
from .pipeline import check_stages, register_cut

__all__ = ["OFM_CUTS", "Consequents", "WeightMultipliers", "AdderTree", "OutputFunction", "OFM",
           "wm_bounds"]

#: Register cut points inside the OFM, in pipeline order: after the WM products (and DM),
#: after NM, after the two FP2F, after the division.
OFM_CUTS = ("wm", "sum", "fp2f", "div")


def _check_plan(plan):
    if not isinstance(plan, TSFIMPlan):
        raise TypeError(f"plan must be a golden.plan.TSFIMPlan (make_plan(spec).tsfim), "
                        f"not {plan!r}")
    return plan


def _tag(k: int) -> str:
    return f"m{-k}" if k < 0 else str(k)


def wm_bounds(plan: TSFIMPlan) -> tuple:
    """Exact integer range ``(lo, hi)`` of every ``a_g = O_g·Z_g``, 0 <= O_g <= 2^M (from the
    plan: ``rules[g].wm_min``, ``wm_max``)."""
    return tuple((r.wm_min, r.wm_max) for r in plan.rules)


class Consequents(wiring.Component):
    """Consequents of all rules (paper eq. (7), §4.2.3), computed without multipliers.

    ``Z_g = rhu(Aq_g·X0 + Bq_g·X1 + Cq_g·2^N, z_shift)`` in the format ``plan.rules[g].z``
    (units 2^-zf). Products by the constants Aq, Bq are shift-add; products by the same constant
    and sums with the same (Aq, Bq) pair are shared between rules; ``Cq·2^N`` and the rounding
    half are one constant per rule.

    Parameters
    ----------
    plan : golden.plan.TSFIMPlan
        Width plan of the TS-FIM.

    Attributes
    ----------
    x0, x1 : In(signed(N + 1))
        Inputs ``[sV.N]``.
    z_<g> : Out(signed(plan.rules[g].z.width))
        Consequent of rule g; also listed in ``z``.

    Notes
    -----
    Latency 0 (combinational). Cost: no multiplier; :attr:`adders` adders (one per extra
    CSD digit of each distinct Aq and Bq, one per distinct (Aq, Bq) pair, one per rule).
    """

    def __init__(self, *, plan):
        self._plan = _check_plan(plan)
        members = {"x0": In(plan.x.shape()), "x1": In(plan.x.shape())}
        for r in plan.rules:
            members[f"z_{r.g}"] = Out(r.z.shape())
        super().__init__(members)
        self.z = [getattr(self, f"z_{r.g}") for r in plan.rules]

    @property
    def plan(self) -> TSFIMPlan:
        return self._plan

    @property
    def latency(self) -> int:
        """Combinational: 0."""
        return 0

    @property
    def adders(self) -> int:
        """Adders of the consequents (none is a multiplier)."""
        rules = self._plan.rules
        count = sum(adder_count(a) for a in {r.aq for r in rules})
        count += sum(adder_count(b) for b in {r.bq for r in rules})
        count += sum(1 for a, b in {(r.aq, r.bq) for r in rules} if a and b)
        return count + len(rules)

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        products = {}
        for i, k, fmt in plan.x_products:
            sig = Signal(fmt.shape(), name=f"x{i}_times_{_tag(k)}")
            # Aq·X0 (or Bq·X1) as shift-add
            m.d.comb += sig.eq(const_mul((self.x0, self.x1)[i], k))
            products[i, k] = sig
        sums = {(a, b): fmt for a, b, fmt in plan.linear}
        linear = {}
        for a, b in sorted({(r.aq, r.bq) for r in plan.rules}):
            terms = [products[i, k] for i, k in ((0, a), (1, b)) if k]
            if len(terms) == 2:
                sig = Signal(sums[a, b].shape(), name=f"lin_{_tag(a)}_{_tag(b)}")
                # Aq·X0 + Bq·X1
                m.d.comb += sig.eq(terms[0] + terms[1])
                linear[a, b] = sig
            elif terms:
                linear[a, b] = terms[0]
            else:
                linear[a, b] = None
        half = 1 << (plan.z_shift - 1) if plan.z_shift else 0
        for r in plan.rules:
            const = (r.cq << plan.x.frac_bits) + half
            lin = linear[r.aq, r.bq]
            # Z_g = rhu(Aq·X0 + Bq·X1 + Cq·2^N, z_shift), rounding half folded into the constant
            full = as_signed(Const(const)) if lin is None else lin + Const(const)
            m.d.comb += self.z[r.g].eq(full[plan.z_shift:plan.z_shift + r.z.width].as_signed())
        return m


class WeightMultipliers(wiring.Component):
    """The weighted-consequent multipliers WM-g (paper §4.2.3, Fig. "WM-g").

    ``a_g = O_g·Z_g``, exact, in the format ``plan.rules[g].wm`` (M + zf fractional bits).

    Parameters
    ----------
    plan : golden.plan.TSFIMPlan
        Width plan of the TS-FIM.

    Attributes
    ----------
    o : In(unsigned(M + 1)).array(F0·F1)
        Rule strengths, ``plan.o``.
    z_<g> : In(signed(plan.rules[g].z.width))
        Consequents (also listed in ``z``).
    a_<g> : Out(signed(plan.rules[g].wm.width))
        Products (also listed in ``a``).

    Notes
    -----
    Latency 0 (combinational). Cost: F0·F1 multipliers of (M+1) by ``rules[g].z.width`` bits
    (the paper's 49 for F0 = F1 = 7), nothing else.
    """

    def __init__(self, *, plan):
        self._plan = _check_plan(plan)
        members = {"o": In(plan.o.shape()).array(len(plan.rules))}
        for r in plan.rules:
            members[f"z_{r.g}"] = In(r.z.shape())
        for r in plan.rules:
            members[f"a_{r.g}"] = Out(r.wm.shape())
        super().__init__(members)
        self.z = [getattr(self, f"z_{r.g}") for r in plan.rules]
        self.a = [getattr(self, f"a_{r.g}") for r in plan.rules]

    @property
    def plan(self) -> TSFIMPlan:
        return self._plan

    @property
    def latency(self) -> int:
        """Combinational: 0."""
        return 0

    @property
    def multipliers(self) -> int:
        """Number of multipliers, F0·F1."""
        return len(self._plan.rules)

    def elaborate(self, platform):
        m = Module()
        for r in self._plan.rules:
            # a_g = O_g·Z_g
            product = self.o[r.g] * self.z[r.g]
            m.d.comb += self.a[r.g].eq(product[:r.wm.width].as_signed())
        return m


class AdderTree(wiring.Component):
    """Balanced adder tree: ``total = Σ_j i_j`` (the NM and DM trees of paper §4.2.3).

    Terms are added pairwise, level by level (depth ⌈log2 terms⌉); every node has the format
    the plan gives it (:func:`golden.plan.adder_tree_plan`: sized from the exact range of the
    terms below it), so nothing can overflow and the root has exactly the width of
    ``[Σ lo_j, Σ hi_j]``.

    Parameters
    ----------
    tree : golden.plan.AdderTreePlan
        The tree (``plan.num_tree``, ``plan.den_tree``).
    bounds : tuple of (int, int)
        Instead of ``tree``: integer range ``(lo, hi)`` of each term (a term is signed when
        ``lo < 0``); the tree is ``adder_tree_plan(bounds)``.

    Attributes
    ----------
    i_<j> : In(...)
        Terms (also listed in ``terms``).
    total : Out(...)
        The sum, signed when any term is.

    Notes
    -----
    Latency 0 (combinational). Cost: terms − 1 adders, no multiplier.
    """

    def __init__(self, *, tree=None, bounds=None):
        if (tree is None) == (bounds is None):
            raise TypeError("AdderTree takes exactly one of tree (a golden.plan.AdderTreePlan) "
                            "and bounds")
        if tree is None:
            if isinstance(bounds, (str, bytes)) or not hasattr(bounds, "__iter__"):
                raise TypeError(f"bounds must be a sequence of (lo, hi) pairs, not {bounds!r}")
            tree = adder_tree_plan(bounds)
        elif not isinstance(tree, AdderTreePlan):
            raise TypeError(f"tree must be a golden.plan.AdderTreePlan, not {tree!r}")
        self._tree = tree
        members = {f"i_{j}": In(fmt.shape()) for j, fmt in enumerate(tree.terms)}
        members["total"] = Out(tree.total.shape())
        super().__init__(members)
        self.terms = [getattr(self, f"i_{j}") for j in range(len(tree.terms))]

    @property
    def tree(self) -> AdderTreePlan:
        return self._tree

    @property
    def bounds(self) -> tuple:
        return self._tree.bounds

    @property
    def depth(self) -> int:
        """Adder levels, ⌈log2 terms⌉."""
        return self._tree.depth

    @property
    def latency(self) -> int:
        """Combinational: 0."""
        return 0

    def elaborate(self, platform):
        m = Module()
        level = list(self.terms)
        for depth, formats in enumerate(self._tree.levels, start=1):
            nxt = []
            for j, fmt in enumerate(formats):
                node = Signal(fmt.shape(), name=f"l{depth}_{j}")
                # node = left + right
                m.d.comb += node.eq(level[2 * j] + level[2 * j + 1])
                nxt.append(node)
            if len(level) % 2:
                nxt.append(level[-1])
            level = nxt
        m.d.comb += self.total.eq(level[0])
        return m


class OutputFunction(wiring.Component):
    """Output function module OFM (paper §4.2.3): weighted average through binary32 division.

    ::

        a_g = O_g·Z_g                 A = Σ_g a_g   (NM)       B = Σ_g O_g   (DM)
        ã = FP2F(A, M + zf)           b̃ = FP2F(B, M)
        q = FDiv(ã, b̃)                VD = F2FP(q, N),   VD = 0 if B = 0

    Parameters
    ----------
    plan : golden.plan.TSFIMPlan
        Width plan of the TS-FIM.
    stages : tuple of str
        Register cuts inside the OFM, an ordered subset of :data:`OFM_CUTS`
        (``"wm"``: after WM-g and DM, ``"sum"``: after NM, ``"fp2f"``, ``"div"``). Default ``()``.

    Attributes
    ----------
    in_valid : In(1)
        Valid strobe of the inputs; travels with the data to ``out_valid``.
    o : In(unsigned(M + 1)).array(F0·F1)
        Rule strengths, ``plan.o``.
    z_<g> : In(signed(plan.rules[g].z.width))
        Consequents (also listed in ``z``).
    out_valid : Out(1)
    vd : Out(signed(N + 1))
        Output ``[sV.N]`` (not gated by ``out_valid``).
    a, num, den, a_f32, b_f32, q_f32, den_zero : Signal
        Intermediate signals, readable in simulation (:meth:`probe_delay` gives their delay).

    Notes
    -----
    Latency ``len(stages)``. Cost: F0·F1 multipliers (WM-g), two adder trees of F0·F1 − 1
    adders, two FP2F, one FDiv, one F2FP.
    """

    def __init__(self, *, plan, stages=()):
        self._plan = _check_plan(plan)
        self._stages = check_stages(stages, OFM_CUTS)
        members = {"in_valid": In(1), "o": In(plan.o.shape()).array(len(plan.rules))}
        for r in plan.rules:
            members[f"z_{r.g}"] = In(r.z.shape())
        members.update({"out_valid": Out(1), "vd": Out(plan.vd.shape())})
        super().__init__(members)
        self.z = [getattr(self, f"z_{r.g}") for r in plan.rules]
        self.a = [Signal(r.wm.shape(), name=f"a_{r.g}") for r in plan.rules]
        self.num = Signal(plan.num.shape(), name="num")
        self.den = Signal(plan.den.shape(), name="den")
        self.a_f32 = Signal(32, name="a_f32")
        self.b_f32 = Signal(32, name="b_f32")
        self.q_f32 = Signal(32, name="q_f32")
        self.den_zero = Signal(name="den_zero")

    @property
    def plan(self) -> TSFIMPlan:
        return self._plan

    @property
    def stages(self) -> tuple:
        return self._stages

    @property
    def latency(self) -> int:
        """Clock cycles from the inputs to ``vd``: ``len(stages)``."""
        return len(self._stages)

    @property
    def multipliers(self) -> int:
        """Multipliers of the OFM, F0·F1 (the WM-g)."""
        return len(self._plan.rules)

    #: Cut that closes the segment computing each probe.
    _PROBE_CUT = {"a": "wm", "den": "wm", "num": "sum", "a_f32": "fp2f", "b_f32": "fp2f",
                  "den_zero": "fp2f", "q_f32": "div", "vd": None}

    def probe_delay(self, name: str) -> int:
        """Clock cycles from the OFM inputs to the probe ``name`` (a, num, den, ..., vd)."""
        if name not in self._PROBE_CUT:
            raise ValueError(f"probe must be one of {sorted(self._PROBE_CUT)}, not {name!r}")
        cut = self._PROBE_CUT[name]
        end = len(OFM_CUTS) if cut is None else OFM_CUTS.index(cut)
        return sum(1 for s in self._stages if OFM_CUTS.index(s) < end)

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        rules = plan.rules
        cut = lambda name, data: register_cut(m, name, name in self._stages, data)

        # WM-g: a_g = O_g·Z_g
        m.submodules.wm = wm = WeightMultipliers(plan=plan)
        for r in rules:
            m.d.comb += [wm.o[r.g].eq(self.o[r.g]), wm.z[r.g].eq(self.z[r.g]),
                         self.a[r.g].eq(wm.a[r.g])]
        # DM: B = Σ_g O_g
        m.submodules.dm = dm = AdderTree(tree=plan.den_tree)
        for r in rules:
            m.d.comb += dm.terms[r.g].eq(self.o[r.g])
        m.d.comb += self.den.eq(dm.total)
        data = {"valid": self.in_valid, "den": self.den}
        data.update({f"a_{r.g}": self.a[r.g] for r in rules})
        data = cut("wm", data)

        # NM: A = Σ_g a_g
        m.submodules.nm = nm = AdderTree(tree=plan.num_tree)
        for r in rules:
            m.d.comb += nm.terms[r.g].eq(data[f"a_{r.g}"])
        m.d.comb += self.num.eq(nm.total)
        data = cut("sum", {"valid": data["valid"], "num": self.num, "den": data["den"]})

        # FP2F: ã = fl32(A·2^-(M+zf)), b̃ = fl32(B·2^-M); den_zero = (B = 0)
        m.submodules.fp2f_a = fp2f_a = FP2F(width=plan.fp2f_a.width,
                                            frac_bits=plan.fp2f_a.frac_bits)
        m.submodules.fp2f_b = fp2f_b = FP2F(width=plan.fp2f_b.width,
                                            frac_bits=plan.fp2f_b.frac_bits)
        m.d.comb += [fp2f_a.value.eq(data["num"]), fp2f_b.value.eq(data["den"]),
                     self.a_f32.eq(fp2f_a.result), self.b_f32.eq(fp2f_b.result),
                     self.den_zero.eq(~data["den"].any())]
        data = cut("fp2f", {"valid": data["valid"], "a_f32": self.a_f32, "b_f32": self.b_f32,
                            "den_zero": self.den_zero})

        # FDiv: q = fl32(ã / b̃)
        m.submodules.fdiv = fdiv = FDiv()
        m.d.comb += [fdiv.a.eq(data["a_f32"]), fdiv.b.eq(data["b_f32"]),
                     self.q_f32.eq(fdiv.q)]
        data = cut("div", {"valid": data["valid"], "q_f32": self.q_f32,
                           "den_zero": data["den_zero"]})

        # F2FP: VD = sat(floor(q·2^N + 1/2), −2^N, 2^N − 1); VD = 0 if B = 0
        m.submodules.f2fp = f2fp = F2FP(n=plan.vd.frac_bits)
        m.d.comb += [f2fp.f.eq(data["q_f32"]),
                     self.vd.eq(Mux(data["den_zero"], 0, f2fp.value)),
                     self.out_valid.eq(data["valid"])]
        return m


#: The paper's name of :class:`OutputFunction`.
OFM = OutputFunction
