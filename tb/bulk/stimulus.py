"""Input streams of the bulk harness, produced chunk by chunk.

A stream is a reset (:data:`RESET_CYCLES` cycles with ``rst = 1``), the body (one sample per
valid cycle; with gaps, a seeded pattern of idle cycles in between) and a flush of
``latency + 1`` idle cycles so that every sample leaves the pipeline. Idle cycles carry random
data on the inputs, which the top must ignore.

Bodies:

- ``random`` (TS-FIMM): a few corners (each input at its minimum, -1, 0, 1 and maximum,
  all pairs), then values uniform over each port's whole range;
- ``random`` (Fuzzy-PI, Fuzzy-PI3): segments of 256 samples, each of one of three kinds so the
  controller leaves and enters saturation: ysp and y uniform over the whole range; a constant
  set point with the error walking a few LSB per sample (small ED: X0 unsaturated at large N,
  the accumulator drifting to a limit and back); errors of log-uniform size and random sign;
- ``random`` (Fuzzy-PI with ``--channels C``): the controller's samples, each tagged with a
  channel (``in_ch``); the channel order comes in segments of 256 samples, each of one kind in
  turn: uniform random, round-robin, runs of one channel on consecutive cycles, two channels
  alternating, a few channels cycled (every distance up to the latency between repeats), one
  hot channel among random ones; when C is not a power of two, 1 % of the samples carry a
  channel number >= C (the top ignores them). Such a stream also has two resets in mid-stream
  (at a third and two thirds of the samples, while samples are in flight), and after every
  reset C cycles in which the top clears its state (``in_ready = 0``): idle, but with a sample
  presented on a tenth of them and on the first and the last, which the top must ignore;
- ``exhaustive`` (TS-FIMM only): every (x0, x1) pair, x0 the slow index.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

__all__ = ["RESET_CYCLES", "CHUNK_CYCLES", "Chunk", "chunks", "exhaustive_count"]

#: Cycles of reset at the start of every stream.
RESET_CYCLES = 2
#: Cycles per chunk handed to the simulator.
CHUNK_CYCLES = 1 << 18


@dataclasses.dataclass
class Chunk:
    """Consecutive cycles of a stream: per-cycle ``rst``, ``valid`` and data inputs."""

    start: int
    rst: np.ndarray
    valid: np.ndarray
    inputs: dict
    #: Cycles whose sample the top ignores (``in_ready = 0``, or a channel number >= C);
    #: None when it takes every valid one.
    blocked: np.ndarray | None = None

    @property
    def taken(self) -> np.ndarray:
        """The cycles whose sample the top takes: valid, not in reset, not blocked."""
        taken = (self.valid == 1) & (self.rst == 0)
        return taken if self.blocked is None else taken & ~self.blocked

    @property
    def cycles(self) -> int:
        return self.rst.shape[0]


def exhaustive_count(inputs) -> int:
    """Number of input pairs of a two-input top: the product of the port ranges."""
    count = 1
    for p in inputs:
        count *= p.max_int - p.min_int + 1
    return count


def _uniform(rng, port, count):
    return rng.integers(port.min_int, port.max_int + 1, count, dtype=np.int64)


class _TSFIMRandom:
    def __init__(self, inputs, rng):
        self._ports = inputs
        self._rng = rng
        corners = []
        for p in inputs:
            vals = sorted({p.min_int, -1 if p.signed else 1, 0, 1, p.max_int})
            corners.append([v for v in vals if p.min_int <= v <= p.max_int])
        pairs = list(itertools.product(*corners))
        self._corners = {p.name: np.array([c[i] for c in pairs], dtype=np.int64)
                         for i, p in enumerate(inputs)}
        self._used = 0

    def take(self, count: int) -> dict:
        out = {p.name: _uniform(self._rng, p, count) for p in self._ports}
        left = len(next(iter(self._corners.values()))) - self._used
        k = min(left, count)
        if k > 0:
            for name, arr in self._corners.items():
                out[name][:k] = arr[self._used:self._used + k]
            self._used += k
        return out


class _ControllerRandom:
    """ysp/y pairs per joint (ports ysp*, y*), segments of three kinds (module docstring)."""

    SEGMENT = 256

    def __init__(self, inputs, rng):
        self._rng = rng
        names = [p.name for p in inputs]
        self._pairs = [(p, next(q for q in inputs if q.name == "y" + p.name[3:]))
                       for p in inputs if p.name.startswith("ysp")]
        if not self._pairs or 2 * len(self._pairs) != len(names):
            raise ValueError(f"a controller top has ports ysp*, y*; not {names}")

    def _pair(self, port, count):
        rng = self._rng
        seg = self.SEGMENT
        nseg = -(-count // seg)
        lo, hi = port.min_int, port.max_int
        kind = rng.integers(0, 3, nseg)
        level = rng.integers(lo // 2, hi // 2 + 1, nseg)
        ysp = np.repeat(level, seg)[:count]
        # kind 0: uniform over the whole range
        uni_ysp, uni_y = _uniform(rng, port, count), _uniform(rng, port, count)
        # kind 1: an error walking a few LSB a sample
        steps = rng.integers(-6, 7, count)
        walk = np.cumsum(steps)
        seg_start = np.repeat(walk[::seg] - steps[::seg], seg)[:count]
        walk = walk - seg_start + np.repeat(rng.integers(-2048, 2049, nseg), seg)[:count]
        # kind 2: log-uniform error size, random sign
        bits = max(1, hi.bit_length())
        size = np.exp2(rng.uniform(0, bits, count)).astype(np.int64)
        logerr = size * rng.choice((-1, 1), count)
        k = np.repeat(kind, seg)[:count]
        err = np.where(k == 1, walk, logerr)
        y = np.clip(ysp - err, lo, hi)
        ysp = np.where(k == 0, uni_ysp, ysp)
        y = np.where(k == 0, uni_y, y)
        return np.clip(ysp, lo, hi).astype(np.int64), y.astype(np.int64)

    def take(self, count: int) -> dict:
        out = {}
        for p, q in self._pairs:
            out[p.name], out[q.name] = self._pair(p, count)
        return out


class _ChannelRandom:
    """A controller's samples (:class:`_ControllerRandom`) tagged with channel numbers in
    segments of the kinds of the module docstring."""

    SEGMENT = 256
    KINDS = 6

    def __init__(self, inputs, rng, *, channels: int, latency: int):
        self._rng = rng
        self._data = _ControllerRandom([p for p in inputs if p.name != "in_ch"], rng)
        self._c = int(channels)
        self._width = next(p for p in inputs if p.name == "in_ch").width
        self._latency = max(1, int(latency))
        self._kind = int(rng.integers(0, self.KINDS))

    def _segment(self, count):
        rng, C, L = self._rng, self._c, self._latency
        self._kind = (self._kind + 1) % self.KINDS
        kind = self._kind
        if kind == 0:                           # uniform random
            return rng.integers(0, C, count)
        if kind == 1:                           # round-robin
            return (int(rng.integers(0, C)) + np.arange(count)) % C
        if kind == 2:                           # runs of one channel, 1 .. 2L + 2 long
            lengths = rng.integers(1, 2 * L + 3, count)
            return np.repeat(rng.integers(0, C, count), lengths)[:count]
        if kind == 3:                           # two channels alternating
            pair = rng.integers(0, C, 2)
            return pair[np.arange(count) % 2]
        if kind == 4:                           # d channels cycled: repeats d cycles apart
            d = int(rng.integers(2, L + 3))
            return rng.integers(0, C, d)[np.arange(count) % d]
        hot = int(rng.integers(0, C))           # one hot channel among random ones
        return np.where(rng.random(count) < 0.5, hot, rng.integers(0, C, count))

    def take(self, count: int) -> dict:
        out = self._data.take(count)
        parts, left = [], count
        while left > 0:
            k = min(left, self.SEGMENT)
            parts.append(self._segment(k))
            left -= k
        ch = np.concatenate(parts).astype(np.int64) if parts else np.zeros(0, np.int64)
        if self._c < 1 << self._width:
            # a channel that does not exist: ignored by the top
            bad = self._rng.random(count) < 0.01
            ch = np.where(bad, self._rng.integers(self._c, 1 << self._width, count), ch)
        out["in_ch"] = ch
        return out


class _Exhaustive:
    """Every combination of the input codes, the first input the most significant."""

    def __init__(self, inputs):
        if not 1 <= len(inputs) <= 2:
            raise ValueError("exhaustive streams are for tops with one or two data inputs "
                             "(the TS-FIMM, a general system with k <= 2)")
        self._ports = inputs
        self._next = 0

    def take(self, count: int) -> dict:
        i = np.arange(self._next, self._next + count, dtype=np.int64)
        self._next += count
        out = {}
        for p in reversed(self._ports):
            width = p.max_int - p.min_int + 1
            i, digit = np.divmod(i, width)
            out[p.name] = p.min_int + digit
        return {p.name: out[p.name] for p in self._ports}


def _gap_pattern(rng, cycles: int, latency: int) -> np.ndarray:
    """A seeded in_valid pattern: ~75 % valid, plus idle bursts up to 2·latency + 3 long."""
    valid = rng.random(cycles) < 0.75
    bursts = rng.integers(0, cycles, max(1, cycles // 500))
    lengths = rng.integers(1, 2 * latency + 4, bursts.size)
    for b, n in zip(bursts.tolist(), lengths.tolist()):
        valid[b:b + n] = False
    return valid


def _reset_chunks(start, inputs, noise, clear_cycles):
    """A reset (:data:`RESET_CYCLES` cycles) and, for a top that clears its state after it,
    the ``clear_cycles`` cycles of the clearing: idle but for a sample on a tenth of them and
    on the first and the last, which the top must ignore."""
    yield Chunk(start, np.ones(RESET_CYCLES, np.uint8), np.zeros(RESET_CYCLES, np.uint8),
                {p.name: _uniform(noise, p, RESET_CYCLES) for p in inputs})
    if clear_cycles:
        n = int(clear_cycles)
        presented = noise.random(n) < 0.1
        presented[[0, -1]] = True           # the first cycle, and the last before in_ready
        yield Chunk(start + RESET_CYCLES, np.zeros(n, np.uint8), presented.astype(np.uint8),
                    {p.name: _uniform(noise, p, n) for p in inputs},
                    blocked=np.ones(n, dtype=bool))


def chunks(*, inputs, samples: int, latency: int, kind: str, design: str, seed: int,
           gaps: bool, chunk_cycles: int = CHUNK_CYCLES, channels: int = 1):
    """Yield the :class:`Chunk` objects of one stream (see the module docstring);
    ``channels`` > 1: a channel-tagged stream of a ``--channels C`` Fuzzy-PI."""
    rng = np.random.default_rng(seed)
    noise = np.random.default_rng([seed, 1])
    clear = int(channels) if channels > 1 else 0
    if kind == "exhaustive":
        body = _Exhaustive(inputs)
    elif design in ("tsfimm", "general"):
        body = _TSFIMRandom(inputs, rng)
    elif clear:
        body = _ChannelRandom(inputs, rng, channels=channels, latency=latency)
    else:
        body = _ControllerRandom(inputs, rng)
    gap_rng = np.random.default_rng([seed, 2])
    # reset (and the clearing after it)
    start = 0
    for chunk in _reset_chunks(start, inputs, noise, clear):
        yield chunk
        start += chunk.cycles
    # the resets in mid-stream of a channel stream: after these many samples
    resets = sorted({samples // 3, 2 * samples // 3} - {0}) if clear else []
    left = samples
    while left > 0:
        if resets and samples - left >= resets[0]:
            resets.pop(0)
            for chunk in _reset_chunks(start, inputs, noise, clear):
                yield chunk
                start += chunk.cycles
        limit = left if not resets else min(left, resets[0] - (samples - left))
        if gaps:
            valid = _gap_pattern(gap_rng, chunk_cycles, latency)
            csum = np.cumsum(valid)
            if csum[-1] > limit:
                cut = int(np.searchsorted(csum, limit)) + 1
                valid = valid[:cut]
            k = int(valid.sum())
        else:
            k = min(limit, chunk_cycles)
            valid = np.ones(k, dtype=bool)
        cycles = valid.shape[0]
        data = body.take(k)
        ins = {}
        for p in inputs:
            arr = _uniform(noise, p, cycles) if gaps else np.empty(cycles, np.int64)
            arr[valid] = data[p.name]
            ins[p.name] = arr
        # a channel number >= C: the top ignores the sample
        blocked = ins["in_ch"] >= channels if clear else None
        yield Chunk(start, np.zeros(cycles, np.uint8), valid.astype(np.uint8), ins,
                    blocked=blocked if blocked is not None and blocked.any() else None)
        start += cycles
        left -= k
    flush = latency + 1
    yield Chunk(start, np.zeros(flush, np.uint8), np.zeros(flush, np.uint8),
                {p.name: _uniform(noise, p, flush) for p in inputs})
