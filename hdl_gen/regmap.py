"""The register map of a retunable core, declared once: its JSON, SystemRDL and C header.

A core's tunable parameters are :class:`Field` objects (name, width, signedness, power-up
value). :func:`layout` places them on a 32-bit AXI4-Lite bus as a list of :class:`Register`
words (the one declaration of the map); everything else is produced from that list:

- :meth:`RegisterMap.to_dict`, a JSON-able dict ``{"bus": "axi4-lite", "data_width": 32,
  "addr_width": A, "commit_addr": X, "registers": [{"name", "addr", "bits", "signed",
  "field"}, ...]}``;
- :meth:`RegisterMap.to_rdl`, the SystemRDL 2.0 text of the map (``<module>.rdl``);
- :meth:`RegisterMap.c_header`, the C header that PeakRDL's ``peakrdl-cheader`` exporter
  writes from that SystemRDL (the ``systemrdl-compiler`` and ``peakrdl-cheader`` packages).

The hardware that answers at these addresses is :class:`hdl_gen.regbank.RegisterBank`
(``docs/regbank.md``).

Layout
------
Byte addresses, every register 4-aligned. The commit register is at address 0 (it reads 0);
the fields follow from address 4 in the order given. A field of up to 32 bits takes one word,
in its low bits: two's complement when it is signed, plain binary when not; the bits above it
are ignored on write and read back as copies of its top bit (signed) or 0 (unsigned). A field
wider than 32 bits takes ``ceil(width / 32)`` consecutive words, the low word first (bits
31..0 of the field at the lowest address); only its top word is narrower than 32 bits, and it
is extended as above. The words of a field of more than one word are named
``<field>_w0``, ``<field>_w1``, ...; a one-word field's register has the field's name.
"""

from __future__ import annotations

import dataclasses
import os
import re
import tempfile

__all__ = ["DATA_WIDTH", "COMMIT_ADDR", "COMMIT_NAME", "MAX_ADDR_WIDTH", "RDL_KEYWORDS",
           "Field", "Register", "RegisterMap", "layout", "rdl_available", "cheader_available"]

#: Width of the data bus, in bits.
DATA_WIDTH = 32
#: Byte address of the commit register.
COMMIT_ADDR = 0
#: Name of the commit register (no field may take it).
COMMIT_NAME = "commit"
#: Widest address ports.
MAX_ADDR_WIDTH = 32
#: Words of SystemRDL 2.0 (keywords and reserved words) that no field may be named.
RDL_KEYWORDS = frozenset("""
    abstract accesstype addressingtype addrmap alias all alternate bit boolean bothedge byte
    compact component componentwidth constraint default encode enum external false field
    fullalign hw inside int internal level longint mem na negedge nonsticky number onreadtype
    onwritetype posedge precedencetype property r rclr real ref reg regalign regfile rset ruser
    rw rw1 shortint shortreal signal signed string struct sw this true type unsigned w w1 wclr
    with within woclr woset wot wr wset wuser wzc wzs wzt""".split())

_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
#: Widest field.
_MAX_FIELD_WIDTH = 1024


@dataclasses.dataclass(frozen=True)
class Field:
    """One tunable parameter of a core.

    Parameters
    ----------
    name : str
        An identifier (a letter, then letters, digits, ``_``), not a SystemRDL keyword and not
        ``commit``; it names the bank's ports ``active_<name>`` and ``previous_<name>``.
    width : int
        Bits, 1 to 1024.
    signed : bool
        Two's complement (True) or plain binary (False).
    init : int
        The value at power-up of the shadow and both banks (the spec the core was generated
        from): in ``[-2**(width-1), 2**(width-1) - 1]`` when signed, ``[0, 2**width - 1]``
        when not.
    """

    name: str
    width: int
    signed: bool = False
    init: int = 0

    def __post_init__(self):
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ValueError(f"field name must be an identifier (a letter, then letters, digits "
                             f"or _), not {self.name!r}")
        if self.name.lower() in RDL_KEYWORDS or self.name == COMMIT_NAME:
            raise ValueError(f"field name {self.name!r} is reserved (a SystemRDL word or the "
                             f"commit register)")
        if isinstance(self.width, bool) or not isinstance(self.width, int) \
                or not 1 <= self.width <= _MAX_FIELD_WIDTH:
            raise ValueError(f"field {self.name}: width must be an integer in "
                             f"[1, {_MAX_FIELD_WIDTH}], not {self.width!r}")
        if not isinstance(self.signed, bool):
            raise ValueError(f"field {self.name}: signed must be True or False, "
                             f"not {self.signed!r}")
        lo, hi = self.range
        if isinstance(self.init, bool) or not isinstance(self.init, int) \
                or not lo <= self.init <= hi:
            raise ValueError(f"field {self.name}: init must be an integer in [{lo}, {hi}], "
                             f"not {self.init!r}")

    @property
    def range(self) -> tuple:
        """(lowest, highest) value of the field."""
        if self.signed:
            return -(1 << (self.width - 1)), (1 << (self.width - 1)) - 1
        return 0, (1 << self.width) - 1

    @property
    def words(self) -> int:
        """32-bit words the field takes on the bus."""
        return -(-self.width // DATA_WIDTH)

    @property
    def init_bits(self) -> int:
        """``init`` as a ``width``-bit pattern (two's complement when signed)."""
        return self.init & ((1 << self.width) - 1)

    def value_of(self, bits: int) -> int:
        """The field's value held in the ``width``-bit pattern ``bits``."""
        bits &= (1 << self.width) - 1
        if self.signed and bits >> (self.width - 1):
            bits -= 1 << self.width
        return bits


@dataclasses.dataclass(frozen=True)
class Register:
    """One 32-bit word of the map.

    Attributes
    ----------
    name : str
        ``<field>`` for a one-word field, ``<field>_w<i>`` for word ``i`` of a wider one.
    addr : int
        Byte address (a multiple of 4).
    bits : int
        Bits of the field in this word (its low bits), 1 to 32.
    signed : bool
        The field's signedness (the word's bits above ``bits`` read as the sign extension).
    field : str
        The field the word belongs to.
    """

    name: str
    addr: int
    bits: int
    signed: bool
    field: str

    def to_dict(self) -> dict:
        """``{"name", "addr", "bits", "signed", "field"}``."""
        return {"name": self.name, "addr": self.addr, "bits": self.bits,
                "signed": self.signed, "field": self.field}


def rdl_available() -> bool:
    """True when the ``systemrdl-compiler`` package can be imported."""
    try:
        import systemrdl  # noqa: F401
    except ImportError:
        return False
    return True


def cheader_available() -> bool:
    """True when ``systemrdl-compiler`` and ``peakrdl-cheader`` can be imported."""
    try:
        import peakrdl_cheader  # noqa: F401
    except ImportError:
        return False
    return rdl_available()


@dataclasses.dataclass(frozen=True)
class RegisterMap:
    """The placed register map (built by :func:`layout`).

    Attributes
    ----------
    fields : tuple of Field
    registers : tuple of Register
        Every field's words, in address order (the commit register is not among them).
    commit_addr : int
        Byte address of the commit register.
    addr_width : int
        Width of the bus's address ports.
    """

    fields: tuple
    registers: tuple
    commit_addr: int
    addr_width: int

    def field(self, name: str) -> Field:
        """The field called ``name``."""
        for f in self.fields:
            if f.name == name:
                return f
        raise KeyError(name)

    def words_of(self, name: str) -> tuple:
        """The registers of field ``name``, low word first."""
        return tuple(r for r in self.registers if r.field == name)

    def to_dict(self) -> dict:
        """The JSON-able description of the map (see the module's docstring)."""
        return {"bus": "axi4-lite", "data_width": DATA_WIDTH, "addr_width": self.addr_width,
                "commit_addr": self.commit_addr,
                "registers": [r.to_dict() for r in self.registers]}

    def to_rdl(self, module: str) -> str:
        """SystemRDL 2.0 text of the map, one ``addrmap`` named ``module``.

        Parameters
        ----------
        module : str
            The name of the core (an identifier); the file is ``<module>.rdl``.

        Every word is a 32-bit ``reg`` holding one field ``value`` of ``bits`` bits
        (``sw = rw; hw = r``) with the power-up value as its ``reset``; the user property
        ``is_signed`` says whether the bits above it read as the sign extension. The commit
        register holds a write-only single-pulse field ``commit``.
        """
        if not isinstance(module, str) or not _NAME.match(module) \
                or module.lower() in RDL_KEYWORDS:
            raise ValueError(f"module must be an identifier that is not a SystemRDL word, "
                             f"not {module!r}")
        lines = [f"// Register map of {module}: AXI4-Lite, 32-bit data, {self.addr_width}-bit "
                 f"byte addresses.",
                 "// Writes go to a shadow bank; writing 1 to commit.commit copies it into the "
                 "active bank.",
                 "property is_signed { type = boolean; component = field; };",
                 "",
                 f"addrmap {module} {{",
                 f'    name = "{module}";',
                 '    desc = "Tunable parameters. Reads return the shadow bank (what was last '
                 'written); a write of 1 to commit.commit copies the shadow bank into the '
                 'active bank at the write response. A field wider than 32 bits spans '
                 'consecutive words, low word first.";',
                 "    default regwidth = 32;",
                 "    default accesswidth = 32;",
                 "    default sw = rw;",
                 "    default hw = r;",
                 "",
                 "    reg {",
                 '        name = "Commit";',
                 '        desc = "Writing a word with bit 0 set (byte lane 0 enabled) copies '
                 'the shadow bank into the active bank; reads 0.";',
                 "        field { sw = w; hw = r; singlepulse; } commit[0:0] = 0;",
                 f"    }} {COMMIT_NAME} @ 0x{self.commit_addr:X};"]
        for f in self.fields:
            words = self.words_of(f.name)
            for i, r in enumerate(words):
                reset = (f.init_bits >> (DATA_WIDTH * i)) & ((1 << r.bits) - 1)
                part = "" if len(words) == 1 else \
                    f" bits {DATA_WIDTH * i + r.bits - 1}..{DATA_WIDTH * i} of"
                ext = "" if r.bits == DATA_WIDTH else (
                    "; bits above it read as its sign extension" if f.signed else
                    "; bits above it read 0")
                kind = "signed" if f.signed else "unsigned"
                lines += ["",
                          "    reg {",
                          f'        name = "{r.name}";',
                          f'        desc = "{part.strip() + " " if part else ""}{f.name} '
                          f'({f.width}-bit {kind}){ext}.";',
                          f"        field {{ is_signed = {'true' if f.signed else 'false'}; }} "
                          f"value[{r.bits - 1}:0] = 0x{reset:X};",
                          f"    }} {r.name} @ 0x{r.addr:X};"]
        lines += ["};", ""]
        return "\n".join(lines)

    def compile_rdl(self, module: str):
        """Compile :meth:`to_rdl` with ``systemrdl-compiler``; return the elaborated root node.

        Raises
        ------
        ImportError
            When ``systemrdl-compiler`` is not installed.
        """
        from systemrdl import RDLCompiler

        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, f"{module}.rdl")
            with open(path, "w") as fh:
                fh.write(self.to_rdl(module))
            rdlc = RDLCompiler()
            rdlc.compile_file(path)
            return rdlc.elaborate(module)

    def c_header(self, module: str) -> str:
        """The C header of the map, written by ``peakrdl-cheader`` from :meth:`to_rdl`.

        Raises
        ------
        ImportError
            When ``systemrdl-compiler`` or ``peakrdl-cheader`` is not installed.
        """
        from peakrdl_cheader.exporter import CHeaderExporter

        root = self.compile_rdl(module)
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, f"{module}.h")
            CHeaderExporter().export(root.top, path)
            with open(path) as fh:
                return fh.read()

    def write_files(self, out_dir, module: str) -> list:
        """Write ``<module>_regs.json``, ``<module>.rdl`` and, when ``peakrdl-cheader`` is
        installed, ``<module>_regs.h`` into ``out_dir``; return the paths written.

        Parameters
        ----------
        out_dir : str or path-like
        module : str
        """
        import json

        os.makedirs(out_dir, exist_ok=True)
        paths = []
        outputs = [(f"{module}_regs.json",
                    json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n"),
                   (f"{module}.rdl", self.to_rdl(module))]
        if cheader_available():
            outputs.append((f"{module}_regs.h", self.c_header(module)))
        for name, text in outputs:
            path = os.path.join(out_dir, name)
            with open(path, "w") as fh:
                fh.write(text)
            paths.append(path)
        return paths


def layout(fields, addr_width: int | None = None) -> RegisterMap:
    """Place ``fields`` on the bus: the commit register at 0, then each field's words.

    Parameters
    ----------
    fields : sequence of Field
        At least one, names unique.
    addr_width : int or None
        Width of the address ports, from the narrowest that holds every word (the map takes
        ``4 * (1 + sum of the fields' words)`` bytes) to 32; None: the narrowest.

    Returns
    -------
    RegisterMap
    """
    fields = tuple(fields)
    if not fields or not all(isinstance(f, Field) for f in fields):
        raise ValueError("fields must be a non-empty sequence of hdl_gen.regmap.Field")
    if len({f.name.lower() for f in fields}) != len(fields):
        raise ValueError("field names must be unique, also ignoring case (the C header's "
                         "macros are upper case)")
    registers, addr, names = [], COMMIT_ADDR + 4, {COMMIT_NAME}
    for f in fields:
        for i in range(f.words):
            name = f.name if f.words == 1 else f"{f.name}_w{i}"
            if name.lower() in names:
                raise ValueError(f"field {f.name}: register name {name!r} is taken twice")
            names.add(name.lower())
            bits = min(DATA_WIDTH, f.width - DATA_WIDTH * i)
            registers.append(Register(name, addr, bits, f.signed, f.name))
            addr += 4
    low = max(2, (addr - 1).bit_length())
    if addr_width is None:
        addr_width = low
    if isinstance(addr_width, bool) or not isinstance(addr_width, int) \
            or not low <= addr_width <= MAX_ADDR_WIDTH:
        raise ValueError(f"addr_width must be an integer in [{low}, {MAX_ADDR_WIDTH}] for "
                         f"{addr // 4} words, not {addr_width!r}")
    return RegisterMap(fields=fields, registers=tuple(registers), commit_addr=COMMIT_ADDR,
                       addr_width=addr_width)
