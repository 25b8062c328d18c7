"""The register bank of a retunable TS-FIM (``--tunable consequents``, docs/tunable.md).

:func:`consequent_fields` lists the :class:`hdl_gen.regmap.Field` of every rule's weight and
consequent coefficients of a plan made in a retunable core's formats
(:func:`golden.general.tunable.tunable_plan`), their power-up values the plan's;
:class:`Params` is what the datapath reads them through: in every stage the active bank when
the sample's bank bit (the value of ``bank`` in the cycle the sample was accepted, carried
down the pipeline) equals ``bank``, else the previous bank (docs/regbank.md, "Pipelined
cores").
"""

from __future__ import annotations

from amaranth.hdl import Mux

from golden.general.tunable import field_names

from .regmap import Field

__all__ = ["SELECTS", "consequent_fields", "Params", "attach_bank", "connect_bank", "image",
           "image_for", "Driver"]

#: How the datapath picks a bank: ``bank`` (the contract), or ``active`` (always the active
#: bank: wrong for samples in flight across a commit; a mutant the benches must reject).
SELECTS = ("bank", "active")


def consequent_fields(plan) -> list:
    """The fields of a retunable core of ``plan`` (``plan.tunable`` set), in map order
    (:func:`golden.general.tunable.field_names`), each with the plan's value as ``init``."""
    fm = plan.tunable
    if fm is None:
        raise ValueError("consequent_fields needs a plan in a retunable core's formats")
    terms = {(o, tm.rule): tm for o, op in enumerate(plan.outputs) for tm in op.terms}
    out = []
    for name, kind, r, o, i in field_names(plan):
        if kind == "p":
            ii, j, q = i
            out.append(Field(name, fm.point_width, True, plan.inputs[ii].mfs[j].points[q]))
        elif kind == "k":
            ii, j, e = i
            out.append(Field(name, fm.k_width, False, plan.inputs[ii].mfs[j].sides[e].k))
        elif kind == "s":
            ii, j, q = i
            out.append(Field(name, fm.sample_width, False,
                             plan.inputs[ii].mfs[j].table.samples[q]))
        elif kind == "w":
            out.append(Field(name, fm.weight_width, False, plan.rules[r].weight_q))
        elif kind == "a":
            out.append(Field(name, fm.coef_width, True, terms[o, r].aq[i]))
        else:
            out.append(Field(name, fm.coef_width, True, terms[o, r].cq))
    return out


def mf_fields(view, i, j, side) -> tuple:
    """``(lo, hi, k)`` field names of side ``side`` of MF j of input i (a ``--tunable all``
    core; ``k`` None for a vertical edge): golden.general.tunable.mf_field's names."""
    from golden.general.tunable import SIDE_POINTS

    mf = view.mfs[i][j]
    lo, hi = SIDE_POINTS[mf.source_kind][side]
    sp = mf.ramps[side]
    return (f"i{i}_m{j}_p{lo}", f"i{i}_m{j}_p{hi}",
            None if sp.lo == sp.hi else f"i{i}_m{j}_k_{sp.direction}")


def sample_fields(view, i, j) -> tuple:
    """The field names S_0 .. S_(2^b) of the table of smooth MF j of input i (a
    ``--tunable all`` core): golden.general.tunable.field_names's ``i<i>_m<j>_s<q>``."""
    return tuple(f"i{i}_m{j}_s{q}" for q in range(view.mfs[i][j].table.size))


def weight_field(view, r) -> str:
    return f"r{r}_w"


def coef_fields(view, o, r) -> tuple:
    """``(names of Aq per input, name of Cq)`` of rule r's consequent on output o."""
    pre = f"r{r}_o{o}" if len(view.outputs) > 1 else f"r{r}"
    return tuple(f"{pre}_a{i}" for i in range(view.k)), f"{pre}_c"


class Params:
    """The tunable parameters as the datapath reads them (see the module docstring).

    ``bank``: the :class:`hdl_gen.regbank.RegisterBank`; ``bit``: the bank bit of the sample
    in the stage being built (set by the builder before each step); ``select`` one of
    :data:`SELECTS`."""

    def __init__(self, bank, select="bank", delay: int = 0):
        if select not in SELECTS:
            raise ValueError(f"select must be one of {', '.join(SELECTS)}, not {select!r}")
        self.bank = bank
        self.select = select
        self.bit = bank.bank
        self.delay = delay

    def sample_bit(self, m, edges=None, name="bank_d"):
        """The bank bit of a sample entering the datapath: ``bank`` itself, or, when the core
        takes its samples ``delay`` edges after the top accepted them (a Fuzzy-PI's IPM before
        the TS-FIM), ``bank`` as it was ``delay`` cycles earlier (a chain of registers in
        ``m``, reset-less as ``bank``), so that the switch point stays the top's acceptance
        edge. ``edges`` (default ``delay``): another depth (a stage of the top that reads
        the bank that many edges after it accepted the sample; ``name`` its registers')."""
        from amaranth.hdl import Signal

        bit = self.bank.bank
        for j in range(self.delay if edges is None else edges):
            reg = Signal(name=f"{name}{j + 1}", reset_less=True)
            m.d.sync += reg.eq(bit)
            bit = reg
        return bit

    def get(self, name):
        active = getattr(self.bank, f"active_{name}")
        if self.bit is self.bank.bank or self.select == "active":
            return active
        previous = getattr(self.bank, f"previous_{name}")
        # the parameters of the sample's own bank: active unless a switch came after it
        return Mux(self.bit == self.bank.bank, active, previous)


def attach_bank(plan, members: dict, latency: int, select: str = "bank", delay: int = 0,
                extra=(), tail: int = 0):
    """The register bank of a retunable core of ``plan`` (None, None when ``plan.tunable`` is
    None): ``(bank, params)``, and its AXI4-Lite ports added to the signature ``members``.
    ``switch_interval`` is the core's ``latency`` (at least 1) plus ``delay`` (the edges from
    the top's acceptance of a sample to the core's, :meth:`Params.sample_bit`), or, with
    ``tail`` (the top reads the bank once more, in the cycle after the core's output: a
    Fuzzy-PI's IM), ``delay + latency + 1``, so that ``previous_*`` still hold the
    parameters of every sample in flight at a switch.
    ``extra``: fields of the top's after the core's own (:class:`hdl_gen.regmap.Field`)."""
    if plan.tunable is None:
        return None, None
    from amaranth.lib.wiring import In, Out

    from .regbank import AXIL_PORTS, RegisterBank

    # the core reads the bank from ``delay`` to ``delay + latency - 1`` edges after the top's
    # acceptance (a core of latency 0, a one-shot Fuzzy-PI's TS-FIM, as it takes the sample:
    # at ``delay``), the top's IM at ``delay + latency``
    bank = RegisterBank(consequent_fields(plan) + list(extra),
                        switch_interval=delay + (latency + 1 if tail else max(latency, 1)))
    for pname, direction, _ in AXIL_PORTS:
        shape = bank.signature.members[pname].shape
        members[pname] = In(shape) if direction == "in" else Out(shape)
    return bank, Params(bank, select, delay)


def connect_bank(m, top, bank) -> None:
    """``bank`` as a submodule of ``m``, its AXI4-Lite ports wired to ``top``'s."""
    from .regbank import AXIL_PORTS

    m.submodules.regbank = bank
    for pname, direction, _ in AXIL_PORTS:
        ours, theirs = getattr(top, pname), getattr(bank, pname)
        m.d.comb += theirs.eq(ours) if direction == "in" else ours.eq(theirs)


def image(meta: dict, plan) -> list:
    """``[(addr, data), ...]``: every word of the fields of ``plan`` (a plan in the formats of
    the retunable core ``meta``, :func:`golden.general.tunable.core_plan`) at the addresses
    of the core's register map (``meta["regmap"]``), low word first, ``data`` an unsigned
    32-bit integer (a field's two's complement in its low bits); the commit (1 at
    ``commit_addr``) last. A Fuzzy-PI core with PI fields (``meta["tunable"]["pi"]``) gets
    those of ``plan.system``'s ``[fuzzypi]`` table (:func:`golden.general.tunable.pi_values`),
    or, for a controller without one (an imported ``.fis``/``.fll``), the core's power-up
    values."""
    values = {f.name: f.init_bits for f in consequent_fields(plan)}
    pi = meta.get("tunable", {}).get("pi")
    if pi is not None:
        from golden.general.tunable import PIFormats, pi_values

        pf = PIFormats.from_dict(pi)
        widths = pf.widths()
        if getattr(plan.system, "fuzzypi", None):
            got = pi_values(pf, plan.system)
        else:
            # a controller without a [fuzzypi] table (an imported .fis/.fll): the core's
            # power-up kp, ki (vmin, vmax), written as they are
            got = {f["name"]: f["init"] for f in meta["tunable"]["fields"] if f["name"] in widths}
        values.update({name: Field(name, widths[name][0], widths[name][1], v).init_bits
                       for name, v in got.items()})
    out, seen = [], {}
    for r in meta["regmap"]["registers"]:
        i = seen.get(r["field"], 0)
        seen[r["field"]] = i + 1
        out.append((r["addr"], (values[r["field"]] >> (32 * i)) & 0xFFFFFFFF))
    out.append((meta["regmap"]["commit_addr"], 1))
    return out


def image_for(meta: dict, system, where: str = "DESIGN.json") -> dict:
    """``{"writes": [{"addr", "data"}, ...]}``: the image that loads controller ``system``
    into the retunable core ``meta`` (``python -m hdl_gen regmap``); a controller of another
    structure, or a value the fields cannot hold, is a one-line ValueError."""
    from golden.general.tunable import core_plan

    plan = core_plan(meta, system, where)
    return {"writes": [{"addr": a, "data": d} for a, d in image(meta, plan)]}


class Driver:
    """Applies an image (``{"writes": [...]}`` of :func:`image_for`, or its JSON file) through
    any ``write(addr, data)`` callable: PYNQ's ``MMIO.write``, a ``/dev/mem`` mapping, a
    debugger's memory write. ``base`` is added to every address::

        from hdl_gen.tunable import Driver
        mmio = pynq.MMIO(BASE, 4096)
        Driver(mmio.write).apply("image.json")
    """

    def __init__(self, write, base: int = 0):
        if not callable(write):
            raise TypeError(f"write must be a callable write(addr, data), not {write!r}")
        self._write, self._base = write, int(base)

    def apply(self, img) -> int:
        """Write every word of ``img`` in order (the commit last); return the words written."""
        if not isinstance(img, dict):
            import json

            with open(img) as fh:
                img = json.load(fh)
        writes = img["writes"]
        for w in writes:
            self._write(self._base + int(w["addr"]), int(w["data"]) & 0xFFFFFFFF)
        return len(writes)
