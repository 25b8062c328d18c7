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

from amaranth.hdl import Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.formats import bits_for_range
from golden.plan import AdderTreePlan, TSFIMPlan, adder_tree_plan

from .constmul import adder_count, as_signed, const_mul
from .pipeline import check_stages, register_cut
from .quotient import QUOTIENT_CUTS, QuotientPath, quotient_cuts
from .variants import delay_to, latency

__all__ = ["OFM_CUTS", "Consequents", "WeightMultipliers", "AdderTree", "OutputFunction", "OFM",
           "wm_bounds", "ofm_cuts", "tree_depth", "TILE_BITS", "ofm_segments"]

#: Register cut points inside the OFM, in pipeline order: after the WM products (and DM),
#: after NM, after the two FP2F, after the division.
OFM_CUTS = ("wm", "sum") + QUOTIENT_CUTS


#: Width of the unsigned low tiles of Z_g when the WM products are split at the ``wm_pp`` cut
#: (17 bits: an 18 x 18 signed multiplier such as the ECP5 MULT18X18D takes O_g and one tile).
TILE_BITS = 17

#: With a register in front of every multiplier (``wm_in``, the ECP5 placements), a top tile of
#: at most this many bits is multiplied in the fabric (a balanced shift-add of its bits) rather
#: than in an 18 x 18 multiplier of its own: the multipliers and the nets in and out of their DSP
#: columns are halved where they crowd the routing (N = 16: 49 instead of 98 multipliers).
LUT_TILE_BITS = 4


def lut_product(m, o, tile, name, *, levels=None):
    """``o · tile`` (``o`` unsigned, ``tile`` signed, at most :data:`LUT_TILE_BITS` bits) as a
    balanced tree of shifted copies of ``o``, the top bit's negative: no multiplier cell.

    Returns the list of terms left after ``levels`` levels of the tree (default: all, one
    term); their sum is the product, so the rest of the tree can follow a register cut."""
    w = len(tile)
    width = len(o) + w + 2
    terms = []
    for i in range(w):
        t = Signal(signed(len(o) + i + 2), name=f"{name}_b{i}")
        m.d.comb += t.eq(Mux(tile[i], o << i, 0) if i < w - 1 else
                         Mux(tile[i], -(o << i), 0))
        terms.append(t)
    level = 0
    while len(terms) > 1 and (levels is None or level < levels):
        level += 1
        nxt = []
        for j in range(0, len(terms), 2):
            if j + 1 == len(terms):
                nxt.append(terms[j])
                continue
            s = Signal(signed(width), name=f"{name}_l{level}_{j // 2}")
            m.d.comb += s.eq(terms[j] + terms[j + 1])
            nxt.append(s)
        terms = nxt
    return terms


def tree_depth(plan) -> int:
    """Levels of the NM and DM adder trees, ⌈log2 F0·F1⌉."""
    return (len(plan.rules) - 1).bit_length()


def ofm_cuts(plan, divider="binary32") -> tuple:
    """Every register cut point of the OFM, in pipeline order.

    ``wm_in`` a second register of O_g and Z_g in front of the multipliers (the placer can put
    it beside the multiplier sites), ``wm_pp`` after the partial products of the WM-g (the product split into tiles of Z_g of
    :data:`TILE_BITS`), ``wm`` after the products, ``wm_p`` a second register after them (the
    DSP48E1 MREG and PREG), ``t1`` .. ``t<D−1>`` after level k of both adder trees, ``sum`` after
    the roots, then the cuts of the quotient (:func:`hdl_gen.quotient.quotient_cuts`).
    """
    levels = tuple(f"t{k}" for k in range(1, tree_depth(plan)))
    return ("wm_in", "wm_pp", "wm", "wm_p") + levels + ("sum",) + quotient_cuts(plan, divider)


def ofm_segments(plan, d) -> dict:
    """``{cut: ns or None}``: the estimated delay of the deep OFM's logic closed by each of
    its cuts before the quotient (``wm_in`` .. ``sum``, :func:`ofm_cuts`) on the delay model
    ``d`` (:class:`hdl_gen.timing.DelayModel`); None: the cut is no point of the structure on
    that target (``wm_pp`` when one multiplier holds O_g·Z_g, ``wm_in`` where the model counts
    the net to the multipliers in their delay)."""
    import math

    n = plan.n
    seg = {}
    # WM-g: one hard multiplier when O_g and Z_g fit, else tiles (wm_pp) and their sum
    wzmax = max(r.z.width for r in plan.rules)
    wm_w = max(r.wm.width for r in plan.rules)
    fits = n + 2 <= d.mul_b and wzmax <= d.mul_a
    # a second register in front of the multipliers: the net to the multiplier sites (placed by
    # hand where the model does not count that net on its own)
    seg["wm_in"] = d.mul_route_ns if d.mul_route_ns > 0 else None
    if fits:
        seg["wm_pp"] = None
        seg["wm"] = d.mul_ns
    else:
        seg["wm_pp"] = d.mul_ns
        top = wzmax % TILE_BITS
        if d.mul_route_ns > 0 and 0 < top <= LUT_TILE_BITS:
            # the top tile's product in the fabric (a balanced tree): its first level before
            # wm_in, beside the net to the multiplier sites, the rest beside the multipliers
            rest = max(0, math.ceil(math.log2(top)) - 1)
            seg["wm_in"] = max(d.mul_route_ns, d.add(plan.o.width + top) + d.lut())
            seg["wm_pp"] = max(d.mul_ns, rest * d.add(plan.o.width + top + 2))
        seg["wm"] = d.add(wm_w)
    seg["wm_p"] = 0.0
    # adder trees: level k adds terms of the level's width (NM is the wider)
    bounds = list(wm_bounds(plan))
    depth = tree_depth(plan)
    for level in range(1, depth + 1):
        nxt = []
        for j in range(0, len(bounds) - 1, 2):
            nxt.append((bounds[j][0] + bounds[j + 1][0], bounds[j][1] + bounds[j + 1][1]))
        if len(bounds) % 2:
            nxt.append(bounds[-1])
        bounds = nxt
        width = max(bits_for_range(lo, hi, signed=True) for lo, hi in bounds)
        seg["sum" if level == depth else f"t{level}"] = d.add(width)
    return seg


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
    cuts : tuple of str
        ``("lin",)`` registers the sums ``Aq·X0 + Bq·X1`` before the constant is added
        (latency 1); default ``()``.
    rules : sequence of int or None
        The rules g whose consequents this instance computes (default: all); only their
        ports ``z_<g>`` exist, and only the products and sums they use are built.

    Attributes
    ----------
    x0, x1 : In(signed(N + 1))
        Inputs ``[sV.N]``.
    z_<g> : Out(signed(plan.rules[g].z.width))
        Consequent of rule g; also listed in ``z``.

    Notes
    -----
    Latency ``len(cuts)`` (0, combinational, by default). Cost: no multiplier; :attr:`adders`
    adders (one per extra CSD digit of each distinct Aq and Bq, one per distinct (Aq, Bq) pair,
    one per rule).
    """

    def __init__(self, *, plan, cuts=(), rules=None):
        self._plan = _check_plan(plan)
        self._cuts = check_stages(cuts, ("lin",), what="cuts")
        every = [r.g for r in plan.rules]
        if rules is None:
            rules = every
        rules = tuple(rules)
        if not rules or any(isinstance(g, bool) or g not in every for g in rules) or \
                len(set(rules)) != len(rules):
            raise ValueError(f"rules must be distinct rule indices in 0..{len(every) - 1}, "
                             f"not {rules!r}")
        self._rules = tuple(r for r in plan.rules if r.g in rules)
        members = {"x0": In(plan.x.shape()), "x1": In(plan.x.shape())}
        for r in self._rules:
            members[f"z_{r.g}"] = Out(r.z.shape())
        super().__init__(members)
        self.z = [getattr(self, f"z_{r.g}") for r in self._rules]

    @property
    def plan(self) -> TSFIMPlan:
        return self._plan

    @property
    def latency(self) -> int:
        """Clock cycles from x to z: ``len(cuts)``."""
        return latency(self._cuts)

    @property
    def adders(self) -> int:
        """Adders of the consequents (none is a multiplier)."""
        rules = self._rules
        count = sum(adder_count(a) for a in {r.aq for r in rules})
        count += sum(adder_count(b) for b in {r.bq for r in rules})
        count += sum(1 for a, b in {(r.aq, r.bq) for r in rules} if a and b)
        return count + len(rules)

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        rules = self._rules
        used = {(0, r.aq) for r in rules} | {(1, r.bq) for r in rules}
        products = {}
        for i, k, fmt in plan.x_products:
            if (i, k) not in used:
                continue
            sig = Signal(fmt.shape(), name=f"x{i}_times_{_tag(k)}")
            # Aq·X0 (or Bq·X1) as shift-add
            m.d.comb += sig.eq(const_mul((self.x0, self.x1)[i], k))
            products[i, k] = sig
        sums = {(a, b): fmt for a, b, fmt in plan.linear}
        linear = {}
        for a, b in sorted({(r.aq, r.bq) for r in rules}):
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
        if self._cuts:
            # register cut between the linear sums and the constant
            regs = register_cut(m, "lin", True, {f"lin_{_tag(a)}_{_tag(b)}": v for (a, b), v
                                                 in linear.items() if v is not None})
            linear = {(a, b): (None if v is None else regs[f"lin_{_tag(a)}_{_tag(b)}"])
                      for (a, b), v in linear.items()}
        half = 1 << (plan.z_shift - 1) if plan.z_shift else 0
        for r in rules:
            const = (r.cq << plan.x.frac_bits) + half
            lin = linear[r.aq, r.bq]
            # Z_g = rhu(Aq·X0 + Bq·X1 + Cq·2^N, z_shift), rounding half folded into the constant
            full = as_signed(Const(const)) if lin is None else lin + Const(const)
            m.d.comb += getattr(self, f"z_{r.g}").eq(
                full[plan.z_shift:plan.z_shift + r.z.width].as_signed())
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

    def __init__(self, *, plan, stages=(), divider="binary32"):
        self._plan = _check_plan(plan)
        self._cuts = ofm_cuts(plan, divider) if divider in ("binary32", "fixed") else OFM_CUTS
        self._stages = check_stages(stages, self._cuts)
        # the deep structure (DM beside NM, level cuts) when a cut of it is enabled
        self._deep = any(c not in OFM_CUTS and c in self._stages
                         for c in self._cuts[:self._cuts.index("sum")])
        members = {"in_valid": In(1), "o": In(plan.o.shape()).array(len(plan.rules))}
        for r in plan.rules:
            members[f"z_{r.g}"] = In(r.z.shape())
        members.update({"out_valid": Out(1), "vd": Out(plan.vd.shape())})
        super().__init__(members)
        self.z = [getattr(self, f"z_{r.g}") for r in plan.rules]
        self.a = [Signal(r.wm.shape(), name=f"a_{r.g}") for r in plan.rules]
        self.num = Signal(plan.num.shape(), name="num")
        self.den = Signal(plan.den.shape(), name="den")
        # the quotient VD = A / B (hdl_gen.quotient), inlined: its probes are the OFM's
        qcuts = quotient_cuts(plan, divider) if divider in ("binary32", "fixed") else ()
        self._quotient = QuotientPath(plan=plan, divider=divider, stages=tuple(
            s for s in self._stages if s in qcuts))
        self.a_f32 = self._quotient.a_f32
        self.b_f32 = self._quotient.b_f32
        self.q_f32 = self._quotient.q_f32
        self.den_zero = self._quotient.den_zero

    @property
    def plan(self) -> TSFIMPlan:
        return self._plan

    @property
    def stages(self) -> tuple:
        return self._stages

    @property
    def cuts(self) -> tuple:
        """Every cut point of this OFM, in order (:func:`ofm_cuts`)."""
        return self._cuts

    @property
    def divider(self) -> str:
        return self._quotient.divider

    @property
    def latency(self) -> int:
        """Clock cycles from the inputs to ``vd``: ``len(stages)``."""
        return latency(self._stages)

    @property
    def multipliers(self) -> int:
        """Multipliers of the OFM, F0·F1 (the WM-g)."""
        return len(self._plan.rules)

    def probe_cut(self, name: str):
        """The cut that closes the segment computing the probe ``name`` (None: the output)."""
        if name == "a":
            return "wm"
        if name == "den":
            return "sum" if self._deep else "wm"
        if name == "num":
            return "sum"
        if name in ("a_f32", "b_f32", "den_zero", "q_f32", "vd"):
            return self._quotient.probe_cut(name)
        raise ValueError(f"probe must be one of a, b_f32, a_f32, den, den_zero, num, q_f32, "
                         f"vd, not {name!r}")

    def probe_delay(self, name: str) -> int:
        """Clock cycles from the OFM inputs to the probe ``name`` (a, num, den, ..., vd)."""
        return delay_to(self._cuts, self._stages, self.probe_cut(name))

    def _elaborate_deep(self, m, cut):
        """WM-g split in tiles, DM beside NM, both trees cut by level (``_deep``)."""
        plan = self._plan
        rules = plan.rules
        data = {"valid": self.in_valid}
        data.update({f"o_{r.g}": self.o[r.g] for r in rules})
        # with wm_in and split products, a top tile of at most LUT_TILE_BITS bits is multiplied
        # in the fabric before wm_in (its product needs no multiplier site, so it is computed
        # while O_g and the lower tiles travel to the DSP columns); only the lower tiles go on
        widths = {r.g: len(self.z[r.g]) for r in rules}
        top = {}
        if "wm_pp" in self._stages and "wm_in" in self._stages:
            for r in rules:
                lo = (widths[r.g] - 1) // TILE_BITS * TILE_BITS
                if lo > 0 and widths[r.g] - lo <= LUT_TILE_BITS:
                    top[r.g] = lo
        for r in rules:
            z = self.z[r.g]
            if r.g in top:
                lo = top[r.g]
                j = lo // TILE_BITS
                # partial product O_g·Z_g[lo:] of the signed top tile, shift-add in the fabric:
                # the first level of its tree before wm_in, the rest beside the multipliers
                terms = lut_product(m, self.o[r.g], z[lo:].as_signed(), f"ppl_{r.g}_{j}",
                                    levels=1)
                data.update({f"hp_{r.g}_{i}": t for i, t in enumerate(terms)})
                z = z[:lo]
            data[f"z_{r.g}"] = z
        data = cut("wm_in", data)
        z_in = {r.g: data.pop(f"z_{r.g}") for r in rules}
        # WM-g: a_g = O_g·Z_g, as Σ_j O_g·Z_g[tile j]·2^(17 j) when the products are split
        if "wm_pp" in self._stages:
            pp = {}
            for r in rules:
                z = z_in[r.g]
                width = widths[r.g]
                for j, lo in enumerate(range(0, width, TILE_BITS)):
                    hi = min(width, lo + TILE_BITS)
                    if r.g in top and lo == top[r.g]:
                        hp = Signal(signed(plan.o.width + (hi - lo) + 1), name=f"pp_{r.g}_{j}")
                        parts = [data.pop(k) for k in sorted(
                            (k for k in data if k.startswith(f"hp_{r.g}_")),
                            key=lambda k: int(k.rsplit("_", 1)[1]))]
                        m.d.comb += hp.eq(sum(parts[1:], parts[0]))
                        pp[f"pp_{r.g}_{j}"] = hp
                        continue
                    tile = z[lo:hi].as_signed() if hi == width else z[lo:hi]
                    sig = Signal(signed(plan.o.width + (hi - lo) + 1), name=f"pp_{r.g}_{j}")
                    # partial product O_g·Z_g[lo:hi] (the top tile signed)
                    m.d.comb += sig.eq(data[f"o_{r.g}"] * tile)
                    pp[f"pp_{r.g}_{j}"] = sig
            data.update(pp)
            data = cut("wm_pp", data)
            for r in rules:
                total = 0
                for j, lo in enumerate(range(0, widths[r.g], TILE_BITS)):
                    total = total + (data[f"pp_{r.g}_{j}"] << lo)
                # a_g = Σ_j pp_j·2^(17 j)
                m.d.comb += self.a[r.g].eq(total[:r.wm.width].as_signed())
        else:
            m.submodules.wm = wm = WeightMultipliers(plan=plan)
            for r in rules:
                m.d.comb += [wm.o[r.g].eq(data[f"o_{r.g}"]), wm.z[r.g].eq(z_in[r.g]),
                             self.a[r.g].eq(wm.a[r.g])]
        nxt = {"valid": data["valid"]}
        nxt.update({f"o_{r.g}": data[f"o_{r.g}"] for r in rules})
        nxt.update({f"a_{r.g}": self.a[r.g] for r in rules})
        data = cut("wm_p", cut("wm", nxt))

        # NM and DM: A = Σ_g a_g, B = Σ_g O_g, pairwise by level, a cut t<k> after level k
        one = 1 << plan.o.frac_bits
        trees = {"nm": [(data[f"a_{r.g}"], lo, hi) for r, (lo, hi) in zip(rules, wm_bounds(plan))],
                 "dm": [(data[f"o_{r.g}"], 0, one) for r in rules]}
        valid = data["valid"]
        depth = tree_depth(plan)
        for level in range(1, depth + 1):
            out = {"valid": valid}
            for tree, terms in trees.items():
                signed_ = any(lo < 0 for _, lo, _ in terms)
                nxt_terms = []
                for j in range(0, len(terms) - 1, 2):
                    (a, alo, ahi), (b, blo, bhi) = terms[j], terms[j + 1]
                    lo, hi = alo + blo, ahi + bhi
                    width = bits_for_range(lo, hi, signed=signed_)
                    node = Signal(signed(width) if signed_ else unsigned(width),
                                  name=f"{tree}_l{level}_{j // 2}")
                    # node = left + right
                    m.d.comb += node.eq(a + b)
                    nxt_terms.append((node, lo, hi))
                if len(terms) % 2:
                    nxt_terms.append(terms[-1])
                trees[tree] = nxt_terms
                out.update({f"{tree}_{j}": v for j, (v, _, _) in enumerate(nxt_terms)})
            if level == depth:
                m.d.comb += [self.num.eq(trees["nm"][0][0]), self.den.eq(trees["dm"][0][0])]
                out = {"valid": valid, "num": self.num, "den": self.den}
            data = cut("sum" if level == depth else f"t{level}", out)
            valid = data["valid"]
            if level < depth:
                for tree in trees:
                    trees[tree] = [(data[f"{tree}_{j}"], lo, hi)
                                   for j, (_, lo, hi) in enumerate(trees[tree])]
        return data

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        rules = plan.rules
        cut = lambda name, data: register_cut(m, name, name in self._stages, data)
        if self._deep:
            data = self._elaborate_deep(m, cut)
            valid, vd = self._quotient.build(m, data["valid"], data["num"], data["den"])
            m.d.comb += [self.vd.eq(vd), self.out_valid.eq(valid)]
            return m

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
        data = cut("wm_p", data)

        # NM: A = Σ_g a_g
        m.submodules.nm = nm = AdderTree(tree=plan.num_tree)
        for r in rules:
            m.d.comb += nm.terms[r.g].eq(data[f"a_{r.g}"])
        m.d.comb += self.num.eq(nm.total)
        data = cut("sum", {"valid": data["valid"], "num": self.num, "den": data["den"]})

        # quotient: VD = A / B in [sV.N], VD = 0 if B = 0
        valid, vd = self._quotient.build(m, data["valid"], data["num"], data["den"])
        m.d.comb += [self.vd.eq(vd), self.out_valid.eq(valid)]
        return m


#: The paper's name of :class:`OutputFunction`.
OFM = OutputFunction
