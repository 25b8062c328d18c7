"""Register cut points of a datapath whose pipeline depth is a parameter.

A datapath is written once as a sequence of combinational segments separated by named cut
points. At each cut that is enabled, every signal crossing it (data and the valid strobe) goes
through a register named ``r_<cut>_<signal>``; at a cut that is not enabled it passes straight
through. Data registers load on every clock (no clock enable); the valid strobe travels with
the data. All registers are in the ``sync`` domain and reset to 0.
"""

from __future__ import annotations

from amaranth.hdl import Signal, Value

__all__ = ["check_stages", "register_cut"]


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


def register_cut(m, cut: str, enabled: bool, data: dict) -> dict:
    """Pass ``data`` (name -> value) through the cut ``cut``.

    When ``enabled``, each value gets a register ``Signal(name=f"r_{cut}_{name}")`` loaded on
    every clock in ``m.d.sync``; the registers are returned under the same names. Otherwise
    ``data`` is returned unchanged.
    """
    if not enabled:
        return dict(data)
    registered = {}
    for name, value in data.items():
        value = Value.cast(value)
        reg = Signal(value.shape(), name=f"r_{cut}_{name}")
        m.d.sync += reg.eq(value)
        registered[name] = reg
    return registered
