"""Register cut points of a datapath whose pipeline depth is a parameter.

A datapath is written once as a sequence of combinational segments separated by named cut
points. At each cut that is enabled, every signal crossing it (data and the valid strobe) goes
through a register named ``r_<cut>_<signal>``; at a cut that is not enabled it passes straight
through. Data registers load on every clock (no clock enable); the valid strobe travels with
the data. All registers are in the ``sync`` domain. Which of them reset to 0 with ``rst`` is
a parameter of every block that builds them, ``reset`` (:data:`RESETS`):

- ``"all"`` (the default): every register resets;
- ``"control"`` (what the generator chooses for a design placed for a target clock,
  ``--fmax``): the data registers of the cuts (:func:`data_register`) carry no reset. They start
  at their initial value 0 and keep their contents through ``rst``; the valid strobes, the
  output register (cut ``out``) and the state of a feedback loop (the IM accumulator; the IPM's
  previous error through a flag that stands for E_prev = 0, ``hdl_gen.ipm.IPM``) still reset,
  so the ports behave exactly as before: after ``rst`` no output is
  valid and ``vd`` is 0 until the first sample comes through. The synchronous reset of a deep
  pipeline would otherwise drive every one of its thousands of flip-flops, a net the router
  cannot spread in one cycle.

The registers of the cuts in :data:`KEEP_CUTS` are copies that synthesis would merge (several
multipliers read the same bits of Z_g); :func:`keep_registers` marks them ``(* keep *)`` in the
Verilog so that each multiplier keeps its own register, which the placer can put beside it.
"""

from __future__ import annotations

import re

from amaranth.hdl import Signal, Value

__all__ = ["KEEP_CUTS", "RESETS", "check_reset", "check_stages", "register_cut",
           "keep_registers", "data_register"]

#: What ``rst`` resets: every register, or the control registers only (see the docstring).
RESETS = ("all", "control")


def check_reset(reset) -> str:
    """Validate a block's ``reset`` parameter (one of :data:`RESETS`); return it."""
    if not isinstance(reset, str) or reset not in RESETS:
        raise ValueError(f"reset must be one of {', '.join(map(repr, RESETS))}, not {reset!r}")
    return reset


def data_register(shape, *, name: str, reset: str = "all") -> Signal:
    """A pipeline data register: a ``Signal`` that resets with ``rst`` unless ``reset`` is
    ``"control"``."""
    return Signal(shape, name=name, reset_less=check_reset(reset) == "control")

#: Cuts whose registers must survive as one copy per reader (Yosys ``opt_merge`` merges
#: flip-flops with the same input unless the cell carries ``keep``).
KEEP_CUTS = ("wm_in",)

_ALWAYS_RE = re.compile(r"^( *)(always @\(posedge \S+\)\n *([\w$]+) <=)", re.M)
_KEPT_DECL_RE = re.compile(r"^ *\(\* keep = 1 \*\)\n *reg (?:signed )?(?:\[\d+:0\] )?([\w$]+)", re.M)
_KEEP_CUT_RE = re.compile(r"^r_(?:" + "|".join(KEEP_CUTS) + r")_(?!valid$)\w+$")


def keep_registers(verilog: str) -> str:
    """``verilog`` with ``(* keep = 32'd1 *)`` on the always blocks of the registers of
    :data:`KEEP_CUTS` and of the registers built with ``register_cut(..., keep=True)`` (whose
    declarations carry ``(* keep = 1 *)``); unchanged when it has none."""
    kept = set(_KEPT_DECL_RE.findall(verilog))

    def mark(mo):
        if mo.group(3) in kept or _KEEP_CUT_RE.match(mo.group(3)):
            return f"{mo.group(1)}(* keep = 32'd1 *)\n{mo.group(1)}{mo.group(2)}"
        return mo.group(0)

    return _ALWAYS_RE.sub(mark, verilog)


def check_stages(stages, order, *, what="stages") -> tuple:
    """Validate an ordered subset of the cut names ``order``; return it as a tuple of str.

    Raises
    ------
    TypeError
        ``stages`` is not a sequence of strings.
    ValueError
        A name is unknown, repeated, or out of order.
    """
    if isinstance(stages, (str, bytes)) or not hasattr(stages, "__iter__"):
        raise TypeError(f"{what} must be a sequence of cut names from {list(order)}, "
                        f"not {stages!r}")
    stages = tuple(stages)
    for name in stages:
        if not isinstance(name, str) or name not in order:
            raise ValueError(f"{what}: unknown cut {name!r}; allowed (in this order): "
                             f"{', '.join(order)}")
    if len(set(stages)) != len(stages):
        raise ValueError(f"{what}: repeated cut in {list(stages)}")
    if list(stages) != sorted(stages, key=order.index):
        raise ValueError(f"{what} must be in pipeline order {', '.join(order)}, "
                         f"not {', '.join(stages)}")
    return stages


def register_cut(m, cut: str, enabled: bool, data: dict, *, keep: bool = False,
                 reset: str = "all") -> dict:
    """Pass ``data`` (name -> value) through the cut ``cut``.

    When ``enabled``, each value gets a register ``Signal(name=f"r_{cut}_{name}")`` loaded on
    every clock in ``m.d.sync``; the registers are returned under the same names. Otherwise
    ``data`` is returned unchanged. The strobe ``valid`` and the registers of the cut ``out``
    always reset; the others are :func:`data_register` (``reset`` as there). ``keep`` marks the registers
    ``(* keep *)`` (one copy per signal even where their inputs are equal, see
    :func:`keep_registers`).
    """
    if not enabled:
        return dict(data)
    registered = {}
    for name, value in data.items():
        value = Value.cast(value)
        attrs = {"keep": 1} if keep and name != "valid" else None
        if name == "valid" or cut == "out":
            reg = Signal(value.shape(), name=f"r_{cut}_{name}", attrs=attrs)
        else:
            reg = data_register(value.shape(), name=f"r_{cut}_{name}", reset=reset)
            if attrs:
                reg.attrs.update(attrs)
        m.d.sync += reg.eq(value)
        registered[name] = reg
    return registered
