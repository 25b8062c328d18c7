"""The Fuzzy-PI controller tops (paper §3, §4): IPM -> TS-FIMM -> IM (the
many-channel core built on it is :mod:`hdl_gen.channels`).

See ``docs/fuzzypi.md`` for the cycle behaviour and the latency of each variant.
"""

from __future__ import annotations

from amaranth.hdl import Module
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.plan import GeneralControllerPlan

from .general import GeneralTSFIM, general_cuts, general_presets
from .general_active import ActiveGeneralTSFIM
from .im import IM
from .ipm import IPM, IPM_CUTS
from .variants import ARCHS

__all__ = ["ARCHS", "IPM", "IM", "ControllerParts", "FuzzyPI", "split_stages", "fuzzypi_presets"]

_PLANS = (GeneralControllerPlan,)
RULES = ("all", "active")


def fuzzypi_presets(plan, divider="binary32") -> dict:
    """``{arch: TS-FIM cuts}`` of the Fuzzy-PI variants for ``plan`` (a
    :class:`~golden.plan.GeneralControllerPlan`): none one-shot (the IM's R register is the
    one register), the TS-FIM's pipeline cuts (:func:`hdl_gen.general.general_presets`)."""
    return {"oneshot": (), "pipeline": general_presets(plan.tsfim, divider)["pipeline"]}


def split_stages(stages):
    """``(ipm_cuts, tsfimm_cuts)`` of a Fuzzy-PI ``stages`` (the IPM's cuts lead)."""
    if stages is None:
        return (), None
    if isinstance(stages, (str, bytes)) or not hasattr(stages, "__iter__"):
        raise TypeError(f"stages must be a sequence of cut names, not {stages!r}")
    stages = tuple(stages)
    ipm = tuple(s for s in stages if s in IPM_CUTS)
    if stages[:len(ipm)] != ipm:
        raise ValueError(f"stages: the IPM cuts {', '.join(IPM_CUTS)} come first, not "
                         f"{', '.join(stages)}")
    return ipm, stages[len(ipm):]


def _check_arch(arch):
    if not isinstance(arch, str) or arch not in ARCHS:
        raise ValueError(f"arch must be one of {', '.join(map(repr, ARCHS))}, not {arch!r}")
    return arch


class ControllerParts:
    """The IPM → TS-FIM → IM chain of a Fuzzy-PI, built once for :class:`FuzzyPI` and
    :class:`hdl_gen.channels.ChannelFuzzyPI`, and its properties."""

    def _build_parts(self, plan, *, arch, stages, divider, rules, target, reset,
                     ipm_state="register", gains=None, input_edges=None, pi_fields=None,
                     pi_init=None):
        """Set the plan, the architecture, the IPM (``gains``: a channel core's
        :class:`~hdl_gen.ipm.IPMGains`) and the TS-FIM core; return the IPM's cuts (the IM is
        the caller's). ``input_edges(ipm_latency, tsfim_latency)``: the edges from the top's
        acceptance of a sample to the IPM's (a channel core's input registers; default
        none). ``pi_fields``: the :class:`golden.general.tunable.PIFormats` of a controller
        whose kp, ki, vmin, vmax are fields of its TS-FIM's bank (``--tunable all``; the IM
        then reads them one edge after the TS-FIM's output), ``pi_init`` their power-up values
        (default: ``plan``'s)."""
        self._plan = plan
        self._pi = pi_fields
        self._arch = _check_arch(arch)
        if stages is None:
            stages = fuzzypi_presets(plan, divider)[arch]
        ipm_cuts, stages = split_stages(stages)
        from .general_timing import tile_bits

        # (gain fields: their products in the multiplier tiles of the target's layout)
        self._ipm = IPM(plan=plan.ipm, cuts=ipm_cuts, reset=reset, state=ipm_state,
                        gains=gains, fields=pi_fields,
                        tile=tile_bits(target) if pi_fields is not None else None,
                        target=target)
        if rules not in RULES:
            raise ValueError(f"rules must be one of {', '.join(RULES)}, not {rules!r}")
        cls = GeneralTSFIM if rules == "all" else ActiveGeneralTSFIM
        # a retunable TS-FIM (docs/tunable.md) takes its samples the IPM's latency (and the
        # top's input registers) after the controller accepted them: its switch point is the
        # controller's acceptance edge
        delay = self._ipm.latency
        if input_edges is not None and stages is not None:
            delay += input_edges(self._ipm.latency, len(stages))
        # (all rules: the TS-FIM's lanes each with its own copy of the IPM's X0, X1 where it
        # spreads its fan-outs, GeneralTSFIM's input_copies)
        extra = {"input_copies": True} if rules == "all" else {}
        if pi_fields is not None:
            if plan.tsfim.tunable is None or plan.tsfim.tunable.kind != "all":
                raise ValueError("pi_fields: the TS-FIM must be retunable (--tunable all); its "
                                 "bank holds the PI fields")
            from .regmap import Field

            init = pi_init or {"pi_kp": plan.ipm.kp_q, "pi_ki": plan.ipm.ki_q,
                               "pi_vmin": plan.im.vmin_q, "pi_vmax": plan.im.vmax_q}
            # (the IM reads the limit fields one edge after the TS-FIM's output)
            extra.update(bank_extra=[Field(name, bits, signed, init[name])
                                     for name, (bits, signed) in pi_fields.widths().items()],
                         bank_tail=int(pi_fields.limits))
        self._tsfimm = cls(plan=plan.tsfim, arch=arch, stages=stages, divider=divider,
                           target=target, reset=reset, bank_delay=delay, **extra)
        return ipm_cuts

    def _pi_params(self, m, im_edges: int):
        """A controller with PI fields: the IPM's kp, ki (the bank of the cycle that takes the
        sample) and the IM's vmin, vmax (the bank of the sample's acceptance, ``im_edges``
        edges before it reaches the IM), wired from the TS-FIM's bank."""
        if self._pi is None:
            return
        from .tunable import Params

        ts = self._tsfimm
        params = Params(ts.regbank, ts.params.select)
        m.d.comb += [self._ipm.kp.eq(params.get("pi_kp")), self._ipm.ki.eq(params.get("pi_ki"))]
        params.bit = params.sample_bit(m, edges=im_edges, name="bank_im")
        m.d.comb += [self._im.vmin.eq(params.get("pi_vmin")),
                     self._im.vmax.eq(params.get("pi_vmax"))]

    def _with_bus(self, members: dict) -> dict:
        """``members`` with a retunable TS-FIM's AXI4-Lite slave (docs/tunable.md) on the
        controller's ports."""
        if self._tsfimm.regbank is not None:
            members.update({name: member for name, member
                            in self._tsfimm.signature.members.items()
                            if name.startswith("s_axil_")})
        return members

    def _connect_bus(self, m) -> None:
        """The controller's AXI4-Lite ports to its TS-FIM's (a retunable one)."""
        if self._tsfimm.regbank is None:
            return
        from .regbank import AXIL_PORTS

        for name, direction, _ in AXIL_PORTS:
            ours, theirs = getattr(self, name), getattr(self._tsfimm, name)
            m.d.comb += theirs.eq(ours) if direction == "in" else ours.eq(theirs)

    @property
    def plan(self):
        """The :class:`~golden.plan.GeneralControllerPlan` (of channel 0 on a channel core)."""
        return self._plan

    @property
    def arch(self):
        """``"oneshot"`` or ``"pipeline"``."""
        return self._arch

    @property
    def stages(self):
        """Register cuts: the IPM's, then the TS-FIMM's."""
        return self._ipm.cuts + self._tsfimm.stages

    @property
    def divider(self):
        return self._tsfimm.divider

    @property
    def ipm(self):
        """The :class:`~hdl_gen.ipm.IPM` instance."""
        return self._ipm

    @property
    def tsfimm(self):
        """The TS-FIM core (:class:`~hdl_gen.general.GeneralTSFIM` or its active-rule variant)."""
        return self._tsfimm

    @property
    def im(self):
        """The :class:`~hdl_gen.im.IM` instance."""
        return self._im


class FuzzyPI(ControllerParts, wiring.Component):
    """One Takagi-Sugeno Fuzzy-PI controller: IPM, TS-FIMM and IM in a row (paper §3, §4).

    Per valid sample (docs/spec.md §2, ``docs/numerics.md``)::

        E  = YSP - Y,   ED = E - E_prev                       (IPM, paper §4.1)
        X0 = sat(rhu(kp_q·ED, N)),  X1 = sat(rhu(ki_q·E, N))
        VD = TSFIM(X0, X1)                                    (TS-FIMM, paper §4.2)
        R  = sat(VD + R_prev, vmin_q, vmax_q)                 (IM, paper §4.3)

    The state is two registers: ``E_prev`` at the front (in the IPM, loaded by the edge that
    takes a valid sample) and ``R_prev`` at the back (the IM's output register, loaded by the
    edge that completes a valid sample). Both advance only on valid samples and reset to 0. A
    new sample may enter on every clock (initiation interval 1): the IM is a one-cycle
    accumulator at the end of the pipeline, so the R_prev that meets sample n is always the R of
    the previous valid sample, whatever the pipeline depth.

    Variants (``arch``):

    - ``"oneshot"`` (Fuzzy-PI-OS): IPM, the whole TS-FIM (``GeneralTSFIM(stages=())``) and the IM adder
      are one combinational path; the R register is the only pipeline register. Latency 1.
    - ``"pipeline"`` (Fuzzy-PI-P): the IPM feeds ``GeneralTSFIM(arch="pipeline")`` (its register cuts,
      the first of which registers x0, x1), then the IM's R register. Latency
      ``GeneralTSFIM(arch="pipeline").latency + 1``.

    ``stages`` overrides the register cuts of either variant: the IPM's (``ipm_e``, ``ipm_p``,
    first) and the TS-FIMM's; the latency is then ``len(stages) + 1``. ``divider`` selects the
    TS-FIMM's quotient.

    ``r`` holds the last R between valid results; ``out_valid`` is 1 for the one cycle a new R
    appears, ``latency`` edges after its sample was taken. A reset clears every register,
    including samples in flight.

    Cost: the IPM (no multiplier, see :class:`~hdl_gen.ipm.IPM`), the TS-FIMM and one adder
    plus two comparisons in the IM.

    Parameters
    ----------
    plan : GeneralControllerPlan
        ``make_system_plan(system)`` of a system with two inputs and one output (a v1 spec
        through :func:`golden.spec.load_spec`; docs/fuzzypi.md).
    arch : str
        ``"oneshot"`` or ``"pipeline"``.
    stages : tuple of str, optional
        Register cuts of the IPM (:data:`hdl_gen.ipm.IPM_CUTS`) and of the TS-FIMM (see
        :class:`~hdl_gen.general.GeneralTSFIM`).
    divider : str
        ``"binary32"`` (default) or ``"fixed"``.
    rules : str
        TS-FIM core: ``"all"`` (:class:`~hdl_gen.general.GeneralTSFIM`, default) or ``"active"``
        (:class:`~hdl_gen.general_active.ActiveGeneralTSFIM`, the same output bit for bit).
    target : str or None
        The device the TS-FIM is laid out for (:class:`~hdl_gen.general.GeneralTSFIM`).
    reset : str
        ``"all"`` (default) or ``"control"``: the data registers of the cuts carry no reset,
        the valid strobes and the state still do (:data:`hdl_gen.pipeline.RESETS`; the
        generator's choice for a design placed for a target clock).
    pi_fields : golden.general.tunable.PIFormats or None
        ``--tunable all`` (``plan.tsfim`` in a retunable core's formats): kp, ki, vmin, vmax
        are fields ``pi_kp`` .. ``pi_vmax`` of the TS-FIM's register bank, after its own
        (docs/tunable.md): the IPM multiplies by the gain fields, the IM compares with the
        limit fields (a deep pipeline's folds them into U, one edge more), each stage reading
        the bank of the sample's own acceptance; the bank's switch interval is the IPM's and
        the TS-FIM's latency plus one (the IM's read). Default None: constants.

    Attributes
    ----------
    in_valid : In(1)
    ysp, y : In(signed(M))
        Set point and plant output, [sM.N].
    out_valid : Out(1)
    r : Out(signed(G))
        Actuator command, [sG.N].
    """

    def __init__(self, *, plan, arch="oneshot", stages=None, divider="binary32", rules="all",
                 target=None, reset="all", pi_fields=None):
        if not isinstance(plan, _PLANS):
            raise TypeError(f"plan must be a GeneralControllerPlan (make_system_plan(system)), "
                            f"not {plan!r}")
        ipm_cuts = self._build_parts(plan, arch=arch, stages=stages, divider=divider,
                                     rules=rules, target=target, reset=reset,
                                     pi_fields=pi_fields)
        # a deep pipeline (any cut beyond the coarse ones) gets the shorter IM loop
        deep = bool(ipm_cuts) or any(c not in general_cuts(plan.tsfim, divider)
                                     for c in self._tsfimm.stages)
        if pi_fields is not None:
            # the limits are fields (ports of the IM), V sized for any R of r's format; a deep
            # pipeline's IM folds them into U in an input register (latency 2)
            from golden.general.tunable import pi_core_im

            self._im = IM(plan=pi_core_im(plan.im), limits="port", parallel=deep)
        else:
            # placed for ECP5: the IM's input register ends the net from the TS-FIM's
            # output register before the loop (docs/deep_pipeline.md, "On ECP5")
            self._im = (IM(plan=plan.im, parallel=True, registered_input=target == "ecp5")
                        if deep else IM(plan=plan.im))
        members = {
            "in_valid": In(1),
            "ysp": In(plan.ipm.y.shape()),
            "y": In(plan.ipm.y.shape()),
            "out_valid": Out(1),
            "r": Out(plan.im.r.shape()),
        }
        super().__init__(self._with_bus(members))

    @property
    def latency(self):
        """Clock edges from a sample to its r: IPM (0) + TS-FIMM + IM (1; 2 for a deep
        pipeline's IM with limit fields)."""
        return self._ipm.latency + self._tsfimm.latency + self._im.latency

    def elaborate(self, platform):
        m = Module()
        m.submodules.ipm = ipm = self._ipm
        m.submodules.tsfimm = ts = self._tsfimm
        m.submodules.im = im = self._im

        # E = YSP - Y, ED = E - E_prev, X0 = sat(Kp ED), X1 = sat(Ki E)
        m.d.comb += [
            ipm.ysp.eq(self.ysp),
            ipm.y.eq(self.y),
            ipm.in_valid.eq(self.in_valid),
        ]
        # VD = TSFIM(X0, X1)
        m.d.comb += [
            ts.x0.eq(ipm.x0),
            ts.x1.eq(ipm.x1),
            ts.in_valid.eq(ipm.out_valid),
        ]
        # R = sat(VD + R_prev, vmin, vmax)
        m.d.comb += [
            im.vd.eq(ts.vd),
            im.in_valid.eq(ts.out_valid),
            self.r.eq(im.r),
            self.out_valid.eq(im.out_valid),
        ]
        self._connect_bus(m)
        # kp, ki, vmin, vmax as fields (--tunable all): the IM reads them with the sample's
        # vd, the IPM's and the TS-FIM's latency after the controller took the sample
        self._pi_params(m, self.latency - self._im.latency)
        return m
