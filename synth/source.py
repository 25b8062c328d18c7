"""The Verilog to synthesise: from the generator (``hdl_gen``) or from any file."""

import re
from dataclasses import dataclass, field

__all__ = ["Source", "Port", "DESIGNS", "ARCHS", "from_generator", "from_file", "parse_ports"]

DESIGNS = ("tsfimm", "fuzzypi")
ARCHS = ("oneshot", "pipeline")


@dataclass(frozen=True)
class Port:
    """A top-level port: name, direction (``'input'``/``'output'``), width, signedness."""

    name: str
    direction: str
    width: int
    signed: bool


@dataclass(frozen=True)
class Source:
    """Verilog text with the name of its top module.

    Attributes
    ----------
    top : str
        Top module name.
    verilog : str
        Verilog-2001 text.
    config : dict
        ``design``, ``arch``, ``N``, ``T`` when it comes from the generator, else empty.
    meta : dict
        The generator's metadata (parameters, latency, ports), else empty.
    """

    top: str
    verilog: str
    config: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    @property
    def ports(self):
        """The top module's ports, parsed from the Verilog."""
        return parse_ports(self.verilog, self.top)


def _check_config(design, arch, n, t):
    if design not in DESIGNS:
        raise ValueError(f"design must be one of {DESIGNS}, not {design!r}")
    if arch not in ARCHS:
        raise ValueError(f"arch must be one of {ARCHS}, not {arch!r}")
    for name, value, lo, hi in (("n", n, 4, 20), ("t", t, 2, 12)):
        if not isinstance(value, int) or isinstance(value, bool):
            raise TypeError(f"{name} must be an int, not {value!r}")
        if not lo <= value <= hi:
            raise ValueError(f"{name} must be in [{lo}, {hi}], not {value!r}")


def from_generator(*, design, arch=None, n=None, t=None, spec=None, **options):
    """Elaborate a configuration with ``hdl_gen.generate.build`` (imported only here).

    ``n`` and ``t`` default to the spec's; ``options`` are the further generator options
    (:mod:`hdl_gen.options`), passed through unchanged.

    Raises
    ------
    ValueError, TypeError
        A parameter is out of range.
    RuntimeError
        ``hdl_gen`` cannot be imported.
    """
    arch = arch or "oneshot"
    if spec is None:
        missing = [f"--{k}" for k, v in (("n", n), ("t", t)) if v is None]
        if missing:
            raise ValueError(f"missing {', '.join(missing)} (or give --spec FILE)")
    _check_config(design, arch, n if n is not None else 8, t if t is not None else 4)
    from hdl_gen import generate

    g = generate.build(design=design, arch=arch, n=n, t=t, spec=spec, **options)
    params = g.meta.get("parameters", {})
    config = {"design": design, "arch": arch, "N": params.get("n", n), "T": params.get("t", t)}
    config.update({k: v for k, v in options.items()})
    return Source(top=g.name, verilog=g.verilog, config=config, meta=dict(g.meta))


def from_file(path, *, top):
    """Read Verilog from ``path``; ``top`` names the top module, which must be defined there."""
    if not isinstance(top, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_$]*", top):
        raise ValueError(f"top must be a Verilog identifier, not {top!r}")
    with open(path) as f:
        text = f.read()
    if not re.search(rf"^\s*module\s+{re.escape(top)}\b", text, re.M):
        raise ValueError(f"top module {top!r} is not defined in {path}")
    return Source(top=top, verilog=text)


_DECL = re.compile(r"^\s*(input|output)\s+(?:wire\s+|reg\s+)?(signed\s+)?(?:\[(\d+):(\d+)\]\s*)?"
                   r"([A-Za-z_][\w$]*)\s*[;,)]", re.M)


def parse_ports(verilog, top):
    """Return the ports of module ``top`` (one declaration per line, as Amaranth writes them)."""
    m = re.search(rf"^\s*module\s+{re.escape(top)}\b.*?^\s*endmodule", verilog, re.M | re.S)
    if not m:
        raise ValueError(f"top module {top!r} not found")
    ports = []
    for d in _DECL.finditer(m.group(0)):
        msb, lsb = d.group(3), d.group(4)
        width = abs(int(msb) - int(lsb)) + 1 if msb is not None else 1
        ports.append(Port(name=d.group(5), direction=d.group(1), width=width,
                          signed=bool(d.group(2))))
    if not ports:
        raise ValueError(f"no port declarations found in module {top!r}")
    return ports
