"""CSV input and output of ``python -m golden eval``, in numpy.

:func:`read_points` reads the float columns ``x0,x1`` of a CSV file (found by name in the header,
in any order; other columns are reported and ignored), :func:`write_results` writes
``x0_int,x1_int,vd_int,vd``. Both work on whole columns (``numpy.loadtxt`` for the parsing, a
byte matrix for the formatting): about a million rows a second, where the ``csv`` module
managed a fifth of that.

Accepted input: UTF-8 text, with or without the byte-order mark that spreadsheets write; ``\\n``
or ``\\r\\n`` line ends; fields optionally in double quotes; blank lines skipped. A field that
is not a number, a row with too few fields, or a NaN or infinity is refused with its line
number.
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

__all__ = ["CSVError", "read_points", "write_results", "exact_decimal"]

_BOM = "\ufeff"


class CSVError(ValueError):
    """Bad CSV input; the message names the line."""


def _header(text: str):
    """(header line number, field names, offset of the first data line)."""
    pos = 0
    line_no = 0
    while pos < len(text):
        end = text.find("\n", pos)
        end = len(text) if end < 0 else end
        line_no += 1
        line = text[pos:end].strip()
        if line:
            fields = [f.strip() for f in next(csv.reader([line]))]
            return line_no, fields, end + 1
        pos = end + 1
    return 0, [], len(text)


def _first_problem(text: str, start: int, first_line: int, columns, ncols: int) -> str:
    """A message naming the first bad data line (slow: only called once something is wrong)."""
    for line_no, line in enumerate(text[start:].split("\n"), start=first_line):
        if not line.strip():
            continue
        fields = next(csv.reader([line]))
        if len(fields) < ncols:
            return (f"input CSV line {line_no}: {len(fields)} field"
                    f"{'' if len(fields) == 1 else 's'}, the header has {ncols}")
        for key, idx in columns:
            raw = fields[idx].strip()
            try:
                value = float(raw)
            except ValueError:
                return f"input CSV line {line_no}: {key} must be a number, not {raw!r}"
            if not math.isfinite(value):
                return f"input CSV line {line_no}: {key} must be a finite number, not {raw!r}"
    return "input CSV: cannot be read as numbers"


def read_points(data, *, warn=None):
    """The columns x0 and x1 of CSV ``data`` (str or bytes) as float64 arrays.

    Parameters
    ----------
    data : str or bytes
    warn : callable or None
        Called with one line of text for each thing that is accepted but worth saying
        (ignored extra columns).

    Raises
    ------
    CSVError
        No x0/x1 header, a field that is not a finite number, a short row; the message names
        the line.
    """
    if isinstance(data, bytes):
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise CSVError(f"input CSV must be UTF-8 text (byte {exc.start} is not); save it "
                           f"as 'CSV UTF-8'") from None
    else:
        text = data
    if text.startswith(_BOM):
        text = text[1:]
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    header_line, fields, start = _header(text)
    if "x0" not in fields or "x1" not in fields:
        raise CSVError(f"input CSV must have a header with columns x0,x1, not {fields}")
    for key in ("x0", "x1"):
        if fields.count(key) > 1:
            raise CSVError(f"input CSV: column {key} appears {fields.count(key)} times in the "
                           f"header")
    columns = [("x0", fields.index("x0")), ("x1", fields.index("x1"))]
    extra = [f for f in fields if f not in ("x0", "x1")]
    if extra and warn is not None:
        warn(f"input CSV: column{'s' if len(extra) > 1 else ''} "
             f"{', '.join(repr(f) for f in extra)} ignored (only x0 and x1 are read)")
    body = text[start:]
    if not body.strip():
        return np.zeros(0), np.zeros(0)
    try:
        values = np.loadtxt(io.StringIO(body), delimiter=",", comments=None, quotechar='"',
                            dtype=np.float64, ndmin=2, usecols=[i for _, i in columns])
    except ValueError:
        raise CSVError(_first_problem(text, start, header_line + 1, columns,
                                      len(fields))) from None
    x0 = np.ascontiguousarray(values[:, 0])
    x1 = np.ascontiguousarray(values[:, 1])
    if not (np.isfinite(x0).all() and np.isfinite(x1).all()):
        raise CSVError(_first_problem(text, start, header_line + 1, columns, len(fields)))
    return x0, x1


_PAIRS = np.array([[48 + d // 10, 48 + d % 10] for d in range(100)], dtype=np.uint8)


def _int_field(values: np.ndarray) -> np.ndarray:
    """Byte matrix of the decimal text of int ``values``, right-aligned, 0 bytes as padding."""
    values = np.asarray(values, dtype=np.int64)
    mag = np.abs(values)
    top = int(mag.max()) if mag.size else 0
    width = len(str(top))
    pairs = (width + 1) // 2
    v = mag.astype(np.int32 if top < 2 ** 31 else np.int64)
    out = np.empty((values.shape[0], 1 + 2 * pairs), dtype=np.uint8)
    for j in range(pairs):
        v, r = np.divmod(v, 100)
        out[:, 2 * (pairs - j) - 1:2 * (pairs - j) + 1] = _PAIRS[r]
    # leading zeros become padding (the last digit stays), the sign sits in front
    ndig = np.ones(values.shape[0], dtype=np.int8)
    for d in range(1, width):
        ndig += mag >= 10 ** d
    col = np.arange(2 * pairs)[None, :]
    digits = out[:, 1:]
    digits[col < (2 * pairs - ndig)[:, None]] = 0
    out[:, 0] = np.where(values < 0, ord("-"), 0)
    return out


def exact_decimal(raw: np.ndarray, frac_bits: int) -> np.ndarray:
    """Byte matrix of the exact decimal text of ``raw / 2^frac_bits`` (``-0.25``, ``1.0``).

    Every dyadic fraction has a finite decimal expansion with at most ``frac_bits``
    fractional digits; trailing zeros are dropped (one kept), so a reader gets the exact value.
    """
    raw = np.asarray(raw, dtype=np.int64)
    mag = np.abs(raw)
    ip = _int_field(np.where(raw < 0, -(mag >> frac_bits), mag >> frac_bits))
    # a negative value with integer part 0 still needs its sign
    neg_zero = (raw < 0) & ((mag >> frac_bits) == 0)
    ip[neg_zero, -2] = ord("-")
    frac = mag & ((1 << frac_bits) - 1)
    width = max(frac_bits, 1)
    digits = np.zeros((raw.shape[0], width), dtype=np.uint8)
    f = frac.astype(np.int32 if frac_bits <= 27 else np.int64)
    mask = (1 << frac_bits) - 1
    for col in range(frac_bits):        # the next digit: (10 f) >> F, then f = 10 f mod 2^F
        f *= 10
        digits[:, col] = f >> frac_bits
        f &= mask
    digits += 48
    # odd / 2^k has exactly k fractional digits: keep F - (trailing zero bits of frac), or 1
    low = frac & -frac
    keep = np.where(frac == 0, 1, frac_bits - (np.frexp(low.astype(np.float64))[1] - 1))
    digits[np.arange(width)[None, :] >= keep[:, None]] = 0
    text = digits
    point = np.full((raw.shape[0], 1), ord("."), dtype=np.uint8)
    return np.concatenate([ip, point, text], axis=1)


def write_results(x0_int, x1_int, vd_int, frac_bits: int) -> bytes:
    """CSV bytes ``x0_int,x1_int,vd_int,vd`` (vd = vd_int / 2^frac_bits, exact decimal)."""
    header = b"x0_int,x1_int,vd_int,vd\n"
    rows = np.asarray(vd_int).shape[0]
    if rows == 0:
        return header
    comma = np.full((rows, 1), ord(","), dtype=np.uint8)
    newline = np.full((rows, 1), ord("\n"), dtype=np.uint8)
    matrix = np.concatenate([_int_field(x0_int), comma, _int_field(x1_int), comma,
                             _int_field(vd_int), comma, exact_decimal(vd_int, frac_bits),
                             newline], axis=1)
    return header + matrix[matrix != 0].tobytes()
