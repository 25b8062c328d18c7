"""A hard multiplier with its own registers: input, pipeline and output (latency 3).

A design placed for a clock (``--fmax MHZ --target ecp5|xc6v``) builds each of its hard
products a·b as a :class:`RegisteredMultiplier`, so that the multiplier block's own registers
close the stages around it instead of fabric flip-flops a net away:

- ``ecp5``: the Lattice MULT18X18D primitive, instantiated with ``REG_INPUTA_CLK``,
  ``REG_INPUTB_CLK``, ``REG_PIPELINE_CLK`` and ``REG_OUTPUT_CLK`` on ``CLK0`` (Yosys's
  ``synth_ecp5`` maps a ``*`` onto a MULT18X18D without any of its registers). Both operands are
  extended to 18-bit two's complement and ``SIGNEDA = SIGNEDB = 1``; the product is
  ``P[35:0]``. Clock enables tied to 1, resets to 0 (the data registers of a placed design carry
  no reset, :func:`hdl_gen.pipeline.control_reset_only`). Yosys has no simulation model of the
  primitive: the generator writes :data:`MODEL_FILE` (``hdl_gen/models/MULT18X18D.v``) beside
  the Verilog of a design that instantiates it (:func:`sim_models`).
- ``xc6v``: plain RTL that Yosys ``synth_xilinx`` packs into one DSP48E1 with AREG, BREG, MREG
  and PREG (its ``xilinx_dsp`` pass): a register on each operand directly in front of the
  ``*``, a register on the product, a second one after it; none of them resets or is ``keep``.

The primitive is instantiated only while elaborating inside :func:`primitives` (as
:func:`hdl_gen.generate.build` converts to Verilog); elsewhere (``amaranth.sim``, which cannot
simulate an instance) the ECP5 multiplier elaborates as the same three registers around a
``*``, cycle for cycle what the primitive computes.

The three register levels are the cuts ``wm_in``, ``wm_p`` and ``wm`` of the general machine
(:mod:`hdl_gen.general_timing`): the net from the fabric to the multiplier's input register,
the multiplication inside the block, its output register. :data:`LATENCY` is what the machine
reads to lay them out.
"""

from __future__ import annotations

import contextlib
import contextvars
import re

from amaranth.hdl import ClockSignal, Const, Instance, Module, Shape, Signal, signed
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

__all__ = ["LATENCY", "TARGETS", "MODEL_FILE", "ECP5_WIDTH", "RegisteredMultiplier",
           "primitives", "primitives_enabled", "sim_models", "model_text", "with_models"]

#: Register levels of a :class:`RegisteredMultiplier`: input, pipeline, output.
LATENCY = 3
#: Targets that have a registered multiplier.
TARGETS = ("ecp5", "xc6v")
#: The simulation model of the ECP5 primitive (package data of ``hdl_gen``), by file name.
MODEL_FILE = "MULT18X18D.v"
#: Operand width of the MULT18X18D (18-bit two's complement).
ECP5_WIDTH = 18

#: The simulation models the generator writes beside a design, by primitive: the registered
#: multiplier's, the registered state memory's (:mod:`hdl_gen.bram`) and the carry cell's of
#: the fused add/subtract adders (:mod:`hdl_gen.carry`).
_MODELS = {"MULT18X18D": MODEL_FILE, "DP16KD": "DP16KD.v", "CCU2C": "CCU2C.v"}
_PRIMITIVES = contextvars.ContextVar("hdl_gen_dsp_primitives", default=False)


@contextlib.contextmanager
def primitives():
    """Elaborate (``verilog.convert``) inside this block to instantiate the device primitives
    (the ECP5 MULT18X18D); outside it a :class:`RegisteredMultiplier` is its behavioural
    equivalent, which ``amaranth.sim`` can run."""
    token = _PRIMITIVES.set(True)
    try:
        yield
    finally:
        _PRIMITIVES.reset(token)


def primitives_enabled() -> bool:
    """Whether the elaboration runs inside :func:`primitives` (the device primitives are
    instantiated) or not (their behavioural equivalents)."""
    return _PRIMITIVES.get()


def _width(shape) -> int:
    """Bits of ``shape`` as an 18-bit two's complement operand needs them."""
    return shape.width + (0 if shape.signed else 1)


class RegisteredMultiplier(wiring.Component):
    """``p = a·b`` through the multiplier block's input, pipeline and output registers.

    Parameters
    ----------
    a_shape, b_shape : amaranth Shape
        The operands (signed or unsigned). On ``ecp5`` each must fit 18-bit two's complement
        (at most 18 bits signed, 17 unsigned).
    target : str
        One of :data:`TARGETS`.

    Attributes
    ----------
    a : In(a_shape)
    b : In(b_shape)
    p : Out(signed(width))
        The exact product of the operands sampled :data:`LATENCY` clock edges earlier
        (``width``: the bits of a signed product of the two shapes).

    Notes
    -----
    Latency :data:`LATENCY` (3), initiation interval 1. The registers load on every clock and
    have no reset; they start at 0. Cost: one MULT18X18D (ecp5) or one DSP48E1 (xc6v).
    """

    def __init__(self, *, a_shape, b_shape, target):
        if target not in TARGETS:
            raise ValueError(f"target must be one of {', '.join(TARGETS)}, not {target!r}")
        a_shape, b_shape = Shape.cast(a_shape), Shape.cast(b_shape)
        if target == "ecp5":
            for what, s in (("a", a_shape), ("b", b_shape)):
                if _width(s) > ECP5_WIDTH:
                    raise ValueError(f"{what}: a MULT18X18D operand has at most 18 bits signed "
                                     f"or 17 unsigned, not {s!r}")
        self._target = target
        self._a_shape, self._b_shape = a_shape, b_shape
        self._p_width = _width(a_shape) + _width(b_shape)
        super().__init__({"a": In(a_shape), "b": In(b_shape),
                          "p": Out(signed(self._p_width))})

    @property
    def latency(self) -> int:
        """Clock edges from ``a``, ``b`` to ``p``: :data:`LATENCY`."""
        return LATENCY

    @property
    def target(self) -> str:
        return self._target

    def elaborate(self, platform):
        m = Module()
        if self._target == "ecp5" and _PRIMITIVES.get():
            self._ecp5(m)
        else:
            self._inferred(m)
        return m

    def _ecp5(self, m):
        a = Signal(signed(ECP5_WIDTH), name="a18")
        b = Signal(signed(ECP5_WIDTH), name="b18")
        p = Signal(2 * ECP5_WIDTH, name="p36")
        # sign- or zero-extension to 18-bit two's complement
        m.d.comb += [a.eq(self.a), b.eq(self.b)]
        ports = {f"i_A{j}": a[j] for j in range(ECP5_WIDTH)}
        ports.update({f"i_B{j}": b[j] for j in range(ECP5_WIDTH)})
        ports.update({f"i_C{j}": Const(0, 1) for j in range(ECP5_WIDTH)})
        ports.update({f"o_P{j}": p[j] for j in range(2 * ECP5_WIDTH)})
        ports.update({"i_SIGNEDA": Const(1, 1), "i_SIGNEDB": Const(1, 1),
                      "i_SOURCEA": Const(0, 1), "i_SOURCEB": Const(0, 1),
                      "i_CLK0": ClockSignal(), "i_CE0": Const(1, 1), "i_RST0": Const(0, 1)})
        # the shift-chain inputs SRIA/SRIB and the clocks, enables and resets 1..3 stay
        # unconnected, as in Yosys's own MULT18X18D mapping (nextpnr cannot route a constant
        # to SRIA/SRIB: they are reached only from the neighbouring block)
        unused = Signal(5 * ECP5_WIDTH + 1, name="unused")
        ports.update({f"o_{pin}{j}": unused[k * ECP5_WIDTH + j]
                      for k, pin in enumerate(("ROA", "ROB", "ROC", "SROA", "SROB"))
                      for j in range(ECP5_WIDTH)})
        ports["o_SIGNEDP"] = unused[-1]
        params = {f"p_REG_{reg}_CLK": "CLK0" for reg in ("INPUTA", "INPUTB", "PIPELINE",
                                                          "OUTPUT")}
        params.update({f"p_REG_{reg}_{kind}": f"{kind}0" for reg in ("INPUTA", "INPUTB",
                                                                      "PIPELINE", "OUTPUT")
                       for kind in ("CE", "RST")})
        params["p_RESETMODE"] = "SYNC"
        m.submodules.mult = Instance("MULT18X18D", **params, **ports)
        m.d.comb += self.p.eq(p.as_signed()[:self._p_width].as_signed())

    def _inferred(self, m):
        # registers directly around the *, no reset, no keep: AREG, BREG, MREG, PREG
        a_r = Signal(self._a_shape, name="a_reg", reset_less=True)
        b_r = Signal(self._b_shape, name="b_reg", reset_less=True)
        m_r = Signal(signed(self._p_width), name="m_reg", reset_less=True)
        p_r = Signal(signed(self._p_width), name="p_reg", reset_less=True)
        m.d.sync += [a_r.eq(self.a), b_r.eq(self.b), m_r.eq(a_r * b_r), p_r.eq(m_r)]
        m.d.comb += self.p.eq(p_r)


_INSTANCE_RE = re.compile(r"^\s*\\?(" + "|".join(_MODELS) + r")\s", re.M)


def _defined(verilog: str, module: str) -> bool:
    return re.search(r"^\s*module\s+\\?" + module + r"\b", verilog, re.M) is not None


def sim_models(verilog: str) -> tuple:
    """File names of the simulation models ``verilog`` needs (the primitives it instantiates
    and does not define, that no simulator knows: :data:`MODEL_FILE`), sorted; ``()`` for
    none."""
    return tuple(sorted({_MODELS[m] for m in _INSTANCE_RE.findall(verilog)
                         if not _defined(verilog, m)}))


def with_models(verilog: str) -> str:
    """``verilog`` followed by the models of :func:`sim_models` (one text for a simulator;
    never for synthesis, where the primitives are the tool's)."""
    return verilog + "".join("\n" + model_text(m) for m in sim_models(verilog))


def model_text(name: str) -> str:
    """The text of the model file ``name`` (one of :func:`sim_models`'s), from the package."""
    from importlib.resources import files

    if name not in _MODELS.values():
        raise ValueError(f"model must be one of {', '.join(sorted(_MODELS.values()))}, "
                         f"not {name!r}")
    return (files("hdl_gen") / "models" / name).read_text()
