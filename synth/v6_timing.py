"""Virtex-6 timing ESTIMATE: static timing analysis of the Yosys xc6v netlist with a stated model.

This is not a Virtex-6 measurement. No Virtex-6 place-and-route runs here; the number is a
register-to-register longest path over Yosys's mapped netlist (LUT, CARRY4, MUXF7/8, DSP48E1,
FD*) with this delay model:

* Cell delays are the ones Yosys ships for its Xilinx timing-driven mapping (ABC9): the ``specify``
  arcs of ``share/xilinx/cells_sim.v`` (LUT1-6, INV, MUXF7, MUXF8, CARRY4; read from the installed
  file at run time), which its comments trace to the prjxray database of the Artix-7 (7-series),
  not to Virtex-6 silicon. DSP48E1 and FD* numbers are the same file's, copied into
  :data:`DSP48E1_PS` and :data:`FF_PS` below because they sit in parameter-dependent functions.
* Routing: every net costs ``route_ps`` (default :data:`ROUTE_PS`), except the dedicated carry
  (CARRY4 CO[3] -> CI) and DSP cascade (PCOUT -> PCIN) connections, which cost nothing. This is an
  assumption, not a measured value; ``route_ps=0`` gives the cell-only lower bound.
* Top-level inputs are treated as driven by a register (clock-to-out added) and outputs as captured
  by one (setup added): the same paths the timing wrapper (:mod:`synth.wrapper`) makes explicit.
* Clock skew, clock uncertainty, I/O buffers and placement are ignored.
"""

import functools
import os
import re
from collections import defaultdict, deque

from .tools import yosys_share_dir

__all__ = ["estimate", "estimate_pair", "cell_arcs", "ROUTE_PS", "ROUTE_PS_HIGH", "FF_PS",
           "DSP48E1_PS", "DSP48E1_FMAX_MHZ", "MODEL_NAME"]

#: Assumed delay of one general-routing net, in ps.
ROUTE_PS = 300

#: The second, less flattering routing delay the estimate is also given at (deep pipelines have
#: short stages where a flat 300 ps per net flatters the result), in ps.
ROUTE_PS_HIGH = 600

#: Upper limit of any clock through a DSP48E1 on the paper's Virtex-6 (speed grade −1): 450 MHz,
#: the −1 DSP48E1 maximum frequency of Xilinx DS152 "Virtex-6 FPGA Data Sheet: DC and Switching
#: Characteristics" (DSP48E1 switching characteristics, F_MAX with all pipeline registers; −2:
#: 540 MHz, −3: 600 MHz). The estimate of a design with DSP48E1 cells is capped there.
DSP48E1_FMAX_MHZ = 450.0

MODEL_NAME = (f"Yosys xilinx/cells_sim.v cell delays (prjxray Artix-7 data) + {ROUTE_PS} ps per "
              "net; ports treated as registered")

#: FD* flip-flops, from cells_sim.v (FDRE: C->Q 303 ps; setup of D -46 ps, taken as 0; CE 109 ps;
#: R/S 404 ps).
FF_PS = {"clk_to_q": 303, "setup": {"D": 0, "CE": 109, "R": 404, "S": 404}}

#: DSP48E1, from the ``\X.required``, ``\X.arrival`` and ``\X.Y.comb`` functions of cells_sim.v,
#: keyed by (USE_MULT, USE_DPORT); USE_PATTERN_DETECT is taken as NO_PATDET.
DSP48E1_PS = {
    ("MULTIPLY", "FALSE"): {
        "comb": {("A", "P"): 2823, ("A", "PCOUT"): 2970, ("B", "P"): 2690, ("B", "PCOUT"): 2838,
                 ("C", "P"): 1325, ("C", "PCOUT"): 1474, ("PCIN", "P"): 1107,
                 ("PCIN", "PCOUT"): 1255},
        "required": {"A": [("AREG", 254), ("MREG", 1416), ("PREG", 2739)],
                     "B": [("BREG", 324), ("MREG", 1285), ("PREG", 2608)],
                     "C": [("CREG", 168), ("PREG", 1244)],
                     "PCIN": [("PREG", 1025)]},
        "arrival": {"P": [("PREG", 329), ("CREG", 1687), ("MREG", 1671), ("AREG", 2952),
                          ("BREG", 2813)],
                    "PCOUT": [("PREG", 435), ("CREG", 1835), ("MREG", 1819), ("AREG", 3098),
                              ("BREG", 2960)]},
    },
    ("MULTIPLY", "TRUE"): {
        "comb": {("A", "P"): 3806, ("A", "PCOUT"): 3954, ("B", "P"): 2690, ("B", "PCOUT"): 2838,
                 ("C", "P"): 1325, ("C", "PCOUT"): 1474, ("D", "P"): 3717, ("D", "PCOUT"): 3700,
                 ("PCIN", "P"): 1107, ("PCIN", "PCOUT"): 1255},
        "required": {"A": [("AREG", 254), ("MREG", 2400), ("ADREG", 1283), ("PREG", 3723)],
                     "B": [("BREG", 324), ("MREG", 1285), ("PREG", 2608)],
                     "C": [("CREG", 168), ("PREG", 1244)],
                     "D": [("DREG", 248), ("ADREG", 1195), ("MREG", 2310), ("PREG", 3635)],
                     "PCIN": [("PREG", 1025)]},
        "arrival": {"P": [("PREG", 329), ("CREG", 1687), ("MREG", 1671), ("AREG", 3935),
                          ("DREG", 3908), ("ADREG", 2958), ("BREG", 2813)],
                    "PCOUT": [("PREG", 435), ("CREG", 1835), ("MREG", 1819), ("AREG", 4083),
                              ("DREG", 4056), ("BREG", 2960), ("ADREG", 2859)]},
    },
    ("NONE", "FALSE"): {
        "comb": {("A", "P"): 1523, ("A", "PCOUT"): 1671, ("B", "P"): 1509, ("B", "PCOUT"): 1658,
                 ("C", "P"): 1325, ("C", "PCOUT"): 1474, ("PCIN", "P"): 1107,
                 ("PCIN", "PCOUT"): 1255},
        "required": {"A": [("AREG", 254), ("PREG", 1441)], "B": [("BREG", 324), ("PREG", 1428)],
                     "C": [("CREG", 168), ("PREG", 1244)], "PCIN": [("PREG", 1025)]},
        "arrival": {"P": [("PREG", 329), ("CREG", 1687), ("AREG", 1632), ("BREG", 1616)],
                    "PCOUT": [("PREG", 435), ("CREG", 1835), ("AREG", 1780), ("BREG", 1765)]},
    },
}

# Registers that stop a DSP48E1 input from reaching P combinationally (cells_sim.v generate block).
_DSP_COMB_BLOCKERS = {"A": ("PREG", "MREG", "AREG", "ADREG"), "B": ("PREG", "MREG", "BREG"),
                      "C": ("PREG", "CREG"), "D": ("PREG", "MREG", "ADREG", "DREG"),
                      "PCIN": ("PREG",)}
_DSP_CASCADE_IN = {"ACIN": "A", "BCIN": "B"}

_SIMPLE_CELLS = ("LUT1", "LUT2", "LUT3", "LUT4", "LUT5", "LUT6", "INV", "MUXF7", "MUXF8", "CARRY4")
_ARC = re.compile(r"\(\s*(\w+)(?:\[(\d+)\])?\s*=>\s*(\w+)(?:\[(\d+)\])?\s*\)\s*=\s*(\d+)\s*;")
_IGNORED = {"GND", "VCC", "$scopeinfo"}


@functools.lru_cache(maxsize=None)
def cell_arcs(path=None):
    """Parse the combinational arcs of the simple cells from ``cells_sim.v``.

    Returns
    -------
    dict
        ``{cell type: [(in pin, in index, out pin, out index, delay ps), ...]}``.
    """
    path = path or os.path.join(yosys_share_dir(), "xilinx", "cells_sim.v")
    with open(path) as f:
        text = f.read()
    arcs = {}
    for name in _SIMPLE_CELLS:
        m = re.search(rf"^module {name}\s*\(.*?^endmodule", text, re.M | re.S)
        if not m:
            raise ValueError(f"cell {name} not found in {path}")
        found = [(a, int(ai or 0), b, int(bi or 0), int(d)) for a, ai, b, bi, d in
                 _ARC.findall(m.group(0))]
        if not found:
            raise ValueError(f"no timing arcs for {name} in {path}")
        arcs[name] = found
    return arcs


def _param(cell, name, default=0):
    v = cell.get("parameters", {}).get(name, default)
    if isinstance(v, str) and re.fullmatch(r"[01]+", v):
        return int(v, 2)
    return v


def _top_module(netlist, top):
    mods = netlist["modules"]
    if top is not None:
        if top not in mods:
            raise ValueError(f"top module {top!r} not in the netlist")
        return mods[top]
    tops = [m for m in mods.values() if int(m.get("attributes", {}).get("top", 0) or 0)]
    if len(tops) != 1:
        raise ValueError("the netlist has no unique top module; pass top=")
    return tops[0]


class _Graph:
    """Timing graph: nodes are net bits (int) or virtual nodes (tuple)."""

    def __init__(self, cells, route_ps):
        self.cells = cells
        self.route_ps = route_ps
        self.succ = defaultdict(list)   # node -> [(dst, cell arc ps, route ps, cell name)]
        self.start = {}                 # node -> arrival at a startpoint (ps)
        self.ends = []                  # (node, setup ps, description, route ps)
        self.driver = {}                # bit -> (cell name, cell type, pin)
        self.unmodelled = set()
        for name, cell in cells.items():
            for pin, direction in cell.get("port_directions", {}).items():
                if direction == "output":
                    for b in cell["connections"].get(pin, []):
                        if isinstance(b, int):
                            self.driver[b] = (name, cell["type"], pin)

    def route(self, bit, sink_type, sink_pin):
        """Routing delay of the net ``bit`` into pin ``sink_pin`` of a ``sink_type`` cell."""
        d = self.driver.get(bit)
        if d is not None:
            if sink_type == "CARRY4" and sink_pin == "CI" and d[1:] == ("CARRY4", "CO"):
                return 0
            if sink_type == "DSP48E1" and sink_pin in ("PCIN", "ACIN", "BCIN") \
                    and d[1] == "DSP48E1":
                return 0
        return self.route_ps

    def edge(self, src, dst, delay, cname, sink_type=None, sink_pin=None):
        if isinstance(src, int):
            r = self.route(src, sink_type, sink_pin)
        elif isinstance(src, tuple):
            r = 0
        else:
            return
        self.succ[src].append((dst, delay, r, cname))

    def startpoint(self, bit, ps):
        if isinstance(bit, int):
            self.start[bit] = max(self.start.get(bit, 0), ps)

    def endpoint(self, bit, setup, desc, sink_type, sink_pin):
        if isinstance(bit, int):
            self.ends.append((bit, setup, desc, self.route(bit, sink_type, sink_pin)))


def _build(cells, route_ps, arcs):
    g = _Graph(cells, route_ps)
    for name, cell in cells.items():
        ctype = cell["type"]
        conn = cell["connections"]
        if ctype in _IGNORED or ctype == "BUFG":
            continue
        if ctype in arcs:
            for a, ai, b, bi, d in arcs[ctype]:
                ins, outs = conn.get(a, []), conn.get(b, [])
                if ai < len(ins) and bi < len(outs) and isinstance(outs[bi], int):
                    g.edge(ins[ai], outs[bi], d, name, ctype, a)
        elif ctype.startswith("FD"):
            for q in conn.get("Q", []):
                g.startpoint(q, FF_PS["clk_to_q"])
            for pin, setup in FF_PS["setup"].items():
                for b in conn.get(pin, []):
                    g.endpoint(b, setup, f"{name}.{pin} ({ctype})", ctype, pin)
        elif ctype == "DSP48E1":
            _dsp(g, name, cell)
        elif ctype == "IBUF":
            for b in conn.get("O", []):
                g.startpoint(b, FF_PS["clk_to_q"])
        elif ctype == "OBUF":
            for b in conn.get("I", []):
                g.endpoint(b, FF_PS["setup"]["D"], f"output buffer {name}", ctype, "I")
        else:
            g.unmodelled.add(ctype)
    return g


def _dsp(g, name, cell):
    conn = cell["connections"]
    mode = (_param(cell, "USE_MULT", "MULTIPLY"), _param(cell, "USE_DPORT", "FALSE"))
    table = DSP48E1_PS.get(mode)
    if table is None:
        g.unmodelled.add(f"DSP48E1(USE_MULT={mode[0]}, USE_DPORT={mode[1]})")
        return
    regs = {r: int(_param(cell, r, 0) or 0) != 0
            for r in ("AREG", "BREG", "CREG", "DREG", "ADREG", "MREG", "PREG")}
    # outputs start at a register: the first one set, in the order of the cells_sim.v functions
    for out, order in table["arrival"].items():
        t = next((ps for reg, ps in order if regs[reg]), None)
        if t is not None:
            for b in conn.get(out, []):
                g.startpoint(b, t)
    for group in ("A", "B", "C", "D", "PCIN"):
        pins = [group] + [c for c, grp in _DSP_CASCADE_IN.items() if grp == group]
        if not any(isinstance(b, int) for p in pins for b in conn.get(p, [])):
            continue
        if any(regs[r] for r in _DSP_COMB_BLOCKERS[group]):
            req = next((ps for reg, ps in table["required"].get(group, []) if regs[reg]), 0)
            for p in pins:
                for b in conn.get(p, []):
                    g.endpoint(b, req, f"{name}.{p} (DSP48E1)", "DSP48E1", p)
            continue
        vnode = (name, group)       # collects the latest bit of the input bus
        for p in pins:
            for b in conn.get(p, []):
                g.edge(b, vnode, 0, name, "DSP48E1", p)
        for (grp, out), d in table["comb"].items():
            if grp == group:
                for ob in conn.get(out, []):
                    if isinstance(ob, int):
                        g.edge(vnode, ob, d, name)


def estimate_pair(netlist, *, top=None, arcs_file=None):
    """The estimate at :data:`ROUTE_PS` and :data:`ROUTE_PS_HIGH` per net, each capped at
    :data:`DSP48E1_FMAX_MHZ` when the netlist has DSP48E1 cells; ``(low, high)`` dicts."""
    return tuple(estimate(netlist, top=top, route_ps=ps, arcs_file=arcs_file)
                 for ps in (ROUTE_PS, ROUTE_PS_HIGH))


def estimate(netlist, *, top=None, route_ps=ROUTE_PS, arcs_file=None):
    """Longest register-to-register path of a flattened Yosys xc6v netlist (an ESTIMATE).

    Parameters
    ----------
    netlist : dict
        Yosys ``write_json`` output after ``synth_xilinx -family xc6v -flatten``.
    top : str, optional
        Top module name (default: the module marked ``top``).
    route_ps : int
        Delay added for every general-routing net, in ps (>= 0).
    arcs_file : str, optional
        ``cells_sim.v`` to read the cell arcs from (default: the installed Yosys's).

    Returns
    -------
    dict
        ``period_ns``, ``fmax_mhz``, ``logic_ns`` and ``route_ns`` (their split on the critical
        path), ``levels`` (cells on the critical path by type), ``startpoint``, ``endpoint``,
        ``unmodelled`` (cell types without a model: they cut paths) and ``model``; with DSP48E1
        cells, ``fmax_mhz`` is capped at :data:`DSP48E1_FMAX_MHZ` (``capped`` says whether the
        cap applied, ``uncapped_fmax_mhz`` keeps the path figure).
    """
    if isinstance(route_ps, bool) or not isinstance(route_ps, (int, float)) or route_ps < 0:
        raise ValueError(f"route_ps must be a number >= 0, not {route_ps!r}")
    cells = _top_module(netlist, top).get("cells", {})
    g = _build(cells, route_ps, cell_arcs(arcs_file))

    # Longest path by Kahn's algorithm over the (acyclic) combinational graph.
    indeg = defaultdict(int)
    for edges in g.succ.values():
        for dst, _, _, _ in edges:
            indeg[dst] += 1
    arrival = dict(g.start)
    pred = {}
    queue = deque(n for n in set(g.succ) | set(g.start) if indeg[n] == 0)
    while queue:
        node = queue.popleft()
        t = arrival.get(node)
        for dst, d, r, cname in g.succ.get(node, ()):
            if t is not None and (dst not in arrival or t + d + r > arrival[dst]):
                arrival[dst] = t + d + r
                pred[dst] = (node, cname, d, r)
            indeg[dst] -= 1
            if indeg[dst] == 0:
                queue.append(dst)
    if any(v > 0 for v in indeg.values()):
        raise ValueError("combinational loop in the netlist; no timing estimate")

    best = None
    for node, setup, desc, r in g.ends:
        if node in arrival:
            total = arrival[node] + r + setup
            if best is None or total > best[0]:
                best = (total, node, desc, r)
    if best is None:
        raise ValueError("no register-to-register path found")
    total, node, desc, route_total = best
    levels = defaultdict(int)
    nets = 1
    n = node
    while n in pred:
        n, cname, d, r = pred[n]
        route_total += r
        if isinstance(n, int):
            levels[cells[cname]["type"]] += 1
            nets += 1
    start = g.driver.get(n)
    model = MODEL_NAME.replace(f"+ {ROUTE_PS} ps", f"+ {route_ps:g} ps")
    fmax = 1e6 / total
    has_dsp = any(c.get("type") == "DSP48E1" for c in cells.values())
    capped = has_dsp and fmax > DSP48E1_FMAX_MHZ
    if has_dsp:
        model += f"; capped at the DSP48E1 limit {DSP48E1_FMAX_MHZ:g} MHz (DS152, -1)"
    return {
        "period_ns": round(max(total / 1000.0, 1000.0 / DSP48E1_FMAX_MHZ if capped else 0), 3),
        "fmax_mhz": round(min(fmax, DSP48E1_FMAX_MHZ) if has_dsp else fmax, 2),
        "uncapped_fmax_mhz": round(fmax, 2),
        "capped": capped,
        "logic_ns": round((total - route_total) / 1000.0, 3),
        "route_ns": round(route_total / 1000.0, 3),
        "route_ps_per_net": route_ps,
        "nets_on_path": nets,
        "levels": dict(sorted(levels.items())),
        "startpoint": f"{start[0]}.{start[2]} ({start[1]})" if start else "input port",
        "endpoint": desc,
        "unmodelled": sorted(g.unmodelled),
        "model": model,
        "label": "ESTIMATE (not a Virtex-6 measurement)",
    }
