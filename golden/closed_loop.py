"""The closed-loop validation of SPEC §6 (paper §6.2): three Fuzzy-PI controllers drive the arm.

One controller per joint (the paper's controller of SPEC §3, Kp = 2000, Ki = 0.1, the
per-joint torque limits of :data:`golden.setpoints.TORQUE_LIMITS_NM`) closes the loop around
the Omni-class arm of :mod:`golden.plant`, sample period t_s = 1e-5 s, 10 s, set points of
:data:`golden.setpoints.SETPOINTS_DEG`, starting at rest at θ = 0.

Timing of one sample n (time n·t_s)::

    y(n)   = sat(rhu(θ(n)·180/π · 2^N))         sensor, raw [sM.N] (round half up, saturate)
    ysp(n) = sat(rhu(setpoint(n) · 2^N))        set point, raw [sM.N], rounded the same way
    r(n)   = FuzzyPI(ysp(n), y(n))              raw [sG.N], the torque r(n)·2^-N N·m
    θ(n+1) = plant step of t_s with r(n) held over [n·t_s, (n+1)·t_s)

The controller is the sample-level model of ``docs/numerics.md`` (no pipeline delay): the torque
computed from y(n) acts during the step n -> n+1, so the first torque that reacts to the set
point acts from t = 0 and θ(n+1) is the first angle it affects. The hardware's pipeline latency
(``latency`` clocks of the generated top) is on the clock of the controller, not on the plant's
sample clock: the RTL-in-the-loop test drives one valid sample per plant step, waits for its
``out_valid`` and only then applies that r(n) over the step n -> n+1 (:class:`GoldenLoop`), so
its loop has exactly this timing and its torques must equal the golden loop's bit for bit.

The float64 loop (:class:`FloatLoop`) uses :class:`golden.reference.FloatFuzzyPI` with no
quantisation anywhere: y(n) = θ(n)·180/π, the exact set point, r(n) applied as it is.

Speed. The fixed-point loop runs every resolution on its own arm of one
:class:`golden.plant.OmniArm` batch and does the IPM and IM arithmetic in Python integers. The
TS-FIM output is memoised per resolution on (X0, X1) by :class:`MemoTSFIM`, which fills its
table in blocks computed by :func:`golden.tsfim.evaluate` itself, so the memoised VD is the golden
VD by construction (the tests check this again against :func:`golden.fuzzypi.run3` on a stretch
of the loop). X0 = sat(2000·ED) takes few values and X1 changes slowly, so the hit rate is high.
"""

from __future__ import annotations

import array
import math
import operator
import time

import numpy as np

from . import tsfim
from .validate import check_int
from .plan import ControllerPlan, make_plan
from .plant import SAMPLE_PERIOD, OmniArm
from .quantise import to_fixed
from .reference import FloatFuzzyPI
from .setpoints import SEGMENTS, SETPOINTS_DEG, TORQUE_LIMITS_NM, samples_per_segment
from .spec import paper_controller

__all__ = [
    "KP",
    "KI",
    "T_BITS",
    "RMS_WINDOW_SECONDS",
    "joint_specs",
    "joint_plans",
    "degrees_to_raw",
    "MemoTSFIM",
    "Trajectory",
    "ClosedLoop",
    "GoldenLoop",
    "FloatLoop",
    "segment_metrics",
    "simulate",
]

#: Proportional gain of every joint (SPEC §6).
KP = 2000.0
#: Integral gain of every joint (SPEC §6).
KI = 0.1
#: Fractional bits T of the MF constants (the paper's Fuzzy-PI configurations; the paper's
#: controller is exact from T = 2, so T does not change the loop).
T_BITS = 10
#: Length of the window at the end of each segment over which the RMS error is taken (s).
RMS_WINDOW_SECONDS = 0.5

#: Degrees per radian, as in :func:`golden.plant.sensor_degrees`.
_DEG_PER_RAD = 180.0 / math.pi


def _resolutions(resolutions):
    if isinstance(resolutions, (int, np.integer)) and not isinstance(resolutions, bool):
        resolutions = (resolutions,)
    try:
        res = tuple(resolutions)
    except TypeError:
        raise TypeError(f"resolutions must be a sequence of integers N, not "
                        f"{resolutions!r}") from None
    if not res:
        raise ValueError("resolutions must hold at least one N")
    return tuple(check_int("N", n, 4, 20) for n in res)


def joint_specs(*, n: int, t: int = T_BITS) -> tuple:
    """The three controllers of SPEC §6 at resolution (n, t): the paper's controller with
    Kp = 2000, Ki = 0.1, ymax = 180 and the torque limits of joint 1, 2, 3.

    Parameters
    ----------
    n : int
        Fractional bits N, 4..20.
    t : int
        Fractional bits T of the MF constants, 2..12.

    Returns
    -------
    tuple of 3 ControllerSpec
    """
    return tuple(paper_controller(n=n, t=t, kp=KP, ki=KI, ymax=180.0, vmin=lo, vmax=hi)
                 for lo, hi in TORQUE_LIMITS_NM)


def joint_plans(*, n: int, t: int = T_BITS) -> tuple:
    """``make_plan`` of each spec of :func:`joint_specs` (tuple of 3 ControllerPlan)."""
    return tuple(make_plan(s) for s in joint_specs(n=n, t=t))


def degrees_to_raw(deg: float, *, lo: int, hi: int, scale: float) -> int:
    """One angle in degrees to raw [sM.N]: round half up, then saturate to [lo, hi].

    The same operation as :func:`golden.quantise.to_fixed` on one Python float (``scale`` =
    2^N, an exact scaling; the rounding is done on the exact scaled value).

    Parameters
    ----------
    deg : float
        Finite angle (degrees).
    lo, hi : int
        Raw range of the format.
    scale : float
        2.0**N.

    Returns
    -------
    int
        Infinities saturate; NaN raises ValueError.
    """
    s = deg * scale
    if s != s:
        raise ValueError(f"deg must be a finite angle, not {deg!r}")
    if s >= hi + 1.0:
        return hi
    if s < lo - 1.0:
        return lo
    low = math.floor(s)
    k = low + (s - low >= 0.5)
    return lo if k < lo else hi if k > hi else k


class MemoTSFIM:
    """The golden TS-FIM, ``VD = golden.tsfim.evaluate(plan, X0, X1)``, memoised on (X0, X1).

    The table is filled lazily in blocks: the first look-up of (X0, X1) evaluates, in one call
    of :func:`golden.tsfim.evaluate`, the ``block`` consecutive X1 values of the aligned block
    that holds X1, at that X0, and keeps them as a Python list. Every VD this class returns is
    therefore a value of the vectorised golden model. Paper §4.2, ``docs/numerics.md`` §TS-FIM.
    Latency: none (a model). Cost: one vectorised evaluation per block first touched; a hit is
    two Python look-ups.

    Parameters
    ----------
    plan : TSFIMPlan or ControllerPlan
        The width plan of the TS-FIM.
    block : int, optional
        X1 values per block, a power of two from 1 to 2^(N+1); default 2^(N-6), at least 16
        (a block costs about one call overhead of ``evaluate`` plus its samples; this size
        balances the two for the loop of SPEC §6).
    """

    def __init__(self, *, plan, block: int | None = None):
        if isinstance(plan, ControllerPlan):
            plan = plan.tsfim
        if not isinstance(plan, tsfim.TSFIMPlan):
            raise TypeError(f"plan must be a TSFIMPlan or a ControllerPlan, not {plan!r}")
        n = plan.n
        if block is None:
            block = min(max(16, 1 << max(n - 6, 0)), 1 << (n + 1))
        block = check_int("block", block, 1, 1 << (n + 1))
        if block & (block - 1):
            raise ValueError(f"block must be a power of two in [1, {1 << (n + 1)}], "
                             f"not {block}")
        self._plan = plan
        self._block = block
        self._shift = block.bit_length() - 1
        self._offset = 1 << n                       # X1 + 2^N >= 0
        self._stride = (1 << (n + 1)) >> self._shift   # blocks per X0 row
        self._lo, self._hi = plan.x.min_int, plan.x.max_int
        self._table = {}
        self._lookups = 0

    @property
    def plan(self):
        """The TS-FIM plan."""
        return self._plan

    @property
    def block(self) -> int:
        """X1 values per block."""
        return self._block

    @property
    def blocks(self) -> int:
        """Blocks evaluated so far."""
        return len(self._table)

    @property
    def evaluated(self) -> int:
        """Samples evaluated by :func:`golden.tsfim.evaluate` so far."""
        return len(self._table) * self._block

    @property
    def table(self) -> dict:
        """The block table (key ``(X0 + 2^N)·stride + (X1 + 2^N) >> log2(block)`` → list of
        VD); the fast loop of :class:`ClosedLoop` reads it directly."""
        return self._table

    def key(self, x0: int, x1: int):
        """``(block key, index in the block)`` of (X0, X1)."""
        i = x1 + self._offset
        return (x0 + self._offset) * self._stride + (i >> self._shift), i & (self._block - 1)

    def fill(self, x0: int, x1: int) -> list:
        """Evaluate (with :func:`golden.tsfim.evaluate`) and store the block of (X0, X1)."""
        lo, hi = self._lo, self._hi
        if not (lo <= x0 <= hi and lo <= x1 <= hi):
            raise ValueError(f"x0, x1 must be in [{lo}, {hi}], not {x0}, {x1}")
        key, _ = self.key(x0, x1)
        start = ((x1 + self._offset) >> self._shift << self._shift) - self._offset
        x1s = np.arange(start, start + self._block, dtype=np.int64)
        vd = tsfim.evaluate(self._plan, np.full(self._block, x0, dtype=np.int64), x1s)
        values = vd.tolist()
        self._table[key] = values
        return values

    def __call__(self, x0: int, x1: int) -> int:
        """VD (raw [sV.N]) for raw [sV.N] integers X0, X1."""
        x0, x1 = operator.index(x0), operator.index(x1)
        key, i = self.key(x0, x1)
        values = self._table.get(key)
        if values is None:
            values = self.fill(x0, x1)
        return values[i]


class Trajectory:
    """A recorded closed-loop run: angles, torques and set points per sample.

    Sample n holds the angle θ(n) the sensor reads and the torque r(n) the controller applies
    over the step n -> n+1 (see the module docstring).

    Attributes
    ----------
    labels : tuple of str
        One label per arm (``"12"``, ``"14"``, ... or ``"float64"``).
    theta_deg : numpy.ndarray, shape (samples, arms, 3)
        θ(n) in degrees (θ·180/π of the plant state, before the sensor's rounding).
    torque_nm : numpy.ndarray, shape (samples, arms, 3)
        r(n) in N·m.
    r_raw : numpy.ndarray of int64, shape (samples, arms, 3), or None
        Raw r(n) of the fixed-point controllers (None for the float64 loop).
    start : int
        Index of the first sample.
    ts : float
        Sample period (s).
    """

    def __init__(self, *, labels, theta_deg, torque_nm, r_raw, start, ts):
        self.labels = tuple(labels)
        self.theta_deg = theta_deg
        self.torque_nm = torque_nm
        self.r_raw = r_raw
        self.start = start
        self.ts = ts

    @property
    def samples(self) -> int:
        """Number of samples recorded."""
        return self.theta_deg.shape[0]

    def arm(self, label: str) -> np.ndarray:
        """θ(n) in degrees of one arm, shape (samples, 3)."""
        return self.theta_deg[:, self.labels.index(label), :]


def _record(buf, arms, samples, dtype):
    return np.frombuffer(buf, dtype=dtype).reshape(samples, arms, 3)


class ClosedLoop:
    """The bit-exact closed loop of SPEC §6 for one or more resolutions N, run together.

    Each resolution drives its own arm of one :class:`golden.plant.OmniArm` batch (an arm's
    trajectory does not depend on the batch it is integrated in), with three Fuzzy-PI
    controllers of :func:`golden.fuzzypi.run`'s arithmetic (paper §3, SPEC §2; TS-FIM by
    :class:`MemoTSFIM`)::

        E = YSP - Y,  ED = E - E_prev,  X0 = sat(rhu(Kp ED, N)),  X1 = sat(rhu(Ki E, N))
        R = sat(TSFIM(X0, X1) + R_prev, vmin, vmax),  τ = R·2^-N

    Latency: none; r(n) from y(n) is applied over the step n -> n+1 (module docstring). Cost per
    sample: one plant step of the batch, and per joint and resolution a few integer operations
    and a table look-up.

    The loop can be advanced sample by sample (:meth:`sensor`, :meth:`control`, :meth:`apply`,
    for an RTL in the loop) or many samples at a time (:meth:`run`, the same arithmetic in one
    Python loop specialised to the plans).

    Parameters
    ----------
    resolutions : int or sequence of int
        The N of each arm, 4..20.
    t : int
        Fractional bits T of the MF constants, 2..12.
    ts : float
        Sample period (s); it must divide the 2-s segments into whole samples.
    block : int, optional
        Block size of the :class:`MemoTSFIM` tables (default: theirs).
    """

    def __init__(self, *, resolutions=(12, 14, 16), t: int = T_BITS,
                 ts: float = SAMPLE_PERIOD, block: int | None = None):
        self._res = _resolutions(resolutions)
        self._t = check_int("t", t, 2, 12)
        self._per = samples_per_segment(ts=ts)
        self._ts = float(ts)
        self._total = SEGMENTS * self._per
        self._plans = tuple(joint_plans(n=n, t=self._t) for n in self._res)
        self._memo = tuple(MemoTSFIM(plan=p[0].tsfim, block=block) for p in self._plans)
        for plans in self._plans:       # the three joints share one TS-FIM (only limits differ)
            if len({p.tsfim for p in plans}) != 1:
                raise ValueError("the three joint controllers must share one TS-FIM plan")
        setpoints = np.array(SETPOINTS_DEG, dtype=np.float64).T          # (segment, joint)
        self._ysp = tuple(tuple(tuple(row) for row in to_fixed(setpoints, p[0].ipm.y).tolist())
                          for p in self._plans)
        self._arm = OmniArm(batch=len(self._res), ts=self._ts)
        self._compiled = None
        self.reset()

    # -- read-only properties -------------------------------------------------------------

    @property
    def resolutions(self) -> tuple:
        """The N of each arm."""
        return self._res

    @property
    def t(self) -> int:
        """Fractional bits T of the MF constants."""
        return self._t

    @property
    def ts(self) -> float:
        """Sample period (s)."""
        return self._ts

    @property
    def plans(self) -> tuple:
        """Per arm, the three joint plans."""
        return self._plans

    @property
    def memo(self) -> tuple:
        """Per arm, its :class:`MemoTSFIM`."""
        return self._memo

    @property
    def latency(self) -> int:
        """Samples from y(n) to the torque r(n) it produces: 0 (sample-level model)."""
        return 0

    @property
    def sample(self) -> int:
        """Index n of the next sample."""
        return self._n

    @property
    def total_samples(self) -> int:
        """Samples of the whole 10-s run."""
        return self._total

    @property
    def theta_deg(self) -> np.ndarray:
        """θ(n) in degrees, shape (arms, 3)."""
        return np.array(self._theta) * _DEG_PER_RAD

    @property
    def registers(self) -> tuple:
        """Per arm and joint, the controller registers (E_prev, R_prev), raw integers."""
        k = len(self._res)
        return tuple(tuple((self._eprev[3 * a + j], self._rprev[3 * a + j]) for j in range(3))
                     for a in range(k))

    # -- sample by sample -----------------------------------------------------------------

    def reset(self) -> None:
        """Back to sample 0: arms at rest at θ = 0, every controller register 0."""
        self._arm.reset()
        self._theta = self._arm.theta.tolist()
        self._eprev = [0] * (3 * len(self._res))
        self._rprev = [0] * (3 * len(self._res))
        self._n = 0
        self._pending = None

    def _check_running(self):
        if self._n >= self._total:
            raise RuntimeError(f"the run is over: {self._total} samples "
                               f"({self._total * self._ts:g} s)")

    def sensor(self) -> tuple:
        """Raw [sM.N] set points and sensor values of sample n, per arm.

        Returns
        -------
        tuple of (ysp, y)
            One pair per arm, each a tuple of 3 Python ints (joints 1, 2, 3).
        """
        self._check_running()
        seg = self._n // self._per
        out = []
        for a, plans in enumerate(self._plans):
            fmt = plans[0].ipm.y
            scale = 2.0 ** plans[0].n
            y = tuple(degrees_to_raw(th * _DEG_PER_RAD, lo=fmt.min_int, hi=fmt.max_int,
                                     scale=scale) for th in self._theta[a])
            out.append((self._ysp[a][seg], y))
        return tuple(out)

    def control(self, sensed) -> tuple:
        """The golden controllers on sample n: r(n) per arm and joint (raw [sG.N] ints).

        Advances the controller registers; call once per sample, before :meth:`apply`.

        Parameters
        ----------
        sensed : sequence of (ysp, y)
            One pair per arm, as returned by :meth:`sensor`.

        Returns
        -------
        tuple of tuple of 3 int
        """
        self._check_running()
        if self._pending == self._n:
            raise RuntimeError(f"control() was already called for sample {self._n}")
        sensed = tuple(sensed)
        if len(sensed) != len(self._res):
            raise ValueError(f"sensed must hold one (ysp, y) pair per arm "
                             f"({len(self._res)}), not {len(sensed)}")
        out = []
        for a, plans in enumerate(self._plans):
            ysp, y = sensed[a]
            row = []
            for j, plan in enumerate(plans):
                p, k = plan.ipm, 3 * a + j
                fmt = p.y
                ys, yy = operator.index(ysp[j]), operator.index(y[j])
                if not (fmt.min_int <= ys <= fmt.max_int and fmt.min_int <= yy <= fmt.max_int):
                    raise ValueError(f"ysp and y must be raw {fmt} in [{fmt.min_int}, "
                                     f"{fmt.max_int}], not {ys}, {yy}")
                n, half = p.n, 1 << (p.n - 1)
                xlo, xhi = -(1 << n), (1 << n) - 1
                # E = YSP - Y, ED = E - E_prev
                e = ys - yy
                ed = e - self._eprev[k]
                # X0 = sat(rhu(kp_q ED, N)), X1 = sat(rhu(ki_q E, N))
                x0 = min(max((p.kp_q * ed + half) >> n, xlo), xhi)
                x1 = min(max((p.ki_q * e + half) >> n, xlo), xhi)
                # R = sat(VD + R_prev, vmin, vmax)
                v = self._memo[a](x0, x1) + self._rprev[k]
                r = min(max(v, plan.im.vmin_q), plan.im.vmax_q)
                self._eprev[k], self._rprev[k] = e, r
                row.append(r)
            out.append(tuple(row))
        self._pending = self._n
        return tuple(out)

    def apply(self, r) -> None:
        """Apply the raw torques r(n) (one triple per arm) over the step n -> n+1.

        Parameters
        ----------
        r : sequence of sequence of 3 int
            Raw [sG.N] torques per arm and joint (the golden ones from :meth:`control`, or an
            RTL's); each must lie within its joint's [vmin_q, vmax_q].
        """
        self._check_running()
        if self._pending != self._n:
            raise RuntimeError(f"call control() for sample {self._n} before apply()")
        r = tuple(tuple(operator.index(v) for v in row) for row in r)
        if len(r) != len(self._res) or any(len(row) != 3 for row in r):
            raise ValueError(f"r must hold 3 torques per arm ({len(self._res)} arms)")
        tau = []
        for a, plans in enumerate(self._plans):
            for j, plan in enumerate(plans):
                if not plan.im.vmin_q <= r[a][j] <= plan.im.vmax_q:
                    raise ValueError(f"r[{a}][{j}] must be in [{plan.im.vmin_q}, "
                                     f"{plan.im.vmax_q}] (joint {j + 1} limits), "
                                     f"not {r[a][j]}")
            lsb = 2.0 ** -plans[0].n
            tau.append([v * lsb for v in r[a]])
        self._theta = self._arm.step(np.array(tau)).tolist()
        self._n += 1
        self._pending = None

    def step(self) -> tuple:
        """One sample with the golden torques: sensor, control, apply; returns r(n) per arm."""
        r = self.control(self.sensor())
        self.apply(r)
        return r

    # -- many samples at once ---------------------------------------------------------------

    def run(self, samples: int | None = None, *, record: bool = True) -> Trajectory | None:
        """Advance ``samples`` samples (default: to the end of the 10-s run).

        The same arithmetic as :meth:`step`, in one loop over Python floats and ints compiled
        for this loop's plans (:func:`_compile_loop`).

        Parameters
        ----------
        samples : int, optional
            Number of samples, at most what is left of the run.
        record : bool
            Return the :class:`Trajectory` of these samples.

        Returns
        -------
        Trajectory or None
        """
        left = self._total - self._n
        if samples is None:
            samples = left
        samples = check_int("samples", samples, 0, left)
        if self._pending == self._n:
            raise RuntimeError(f"sample {self._n} is half done (control() without apply())")
        arms = len(self._res)
        rads = array.array("d")
        raws = array.array("q")
        start = self._n
        self._advance(samples, rads if record else None, raws if record else None)
        if not record:
            return None
        # θ·180/π elementwise: the same float64 product as the sensor's
        theta_deg = _record(rads, arms, samples, np.float64) * _DEG_PER_RAD
        r_raw = _record(raws, arms, samples, np.int64)
        lsb = np.array([2.0 ** -n for n in self._res])[None, :, None]
        return Trajectory(labels=[str(n) for n in self._res], theta_deg=theta_deg,
                          torque_nm=r_raw * lsb, r_raw=r_raw, start=start, ts=self._ts)

    def _advance(self, samples, rads, raws):
        if self._compiled is None:
            self._compiled = _compile_loop(self)
        state = list(zip(self._eprev, self._rprev))
        theta, state = self._compiled(self._n, samples, self._theta, state,
                                      None if rads is None else rads.extend,
                                      None if raws is None else raws.extend)
        self._eprev[:] = [e for e, _ in state]
        self._rprev[:] = [r for _, r in state]
        self._theta = theta
        self._n += samples
        self._pending = None


# One joint controller of the compiled loop, sample n: arm a, joint j, register pair k = 3a + j.
# Every constant of the plan is a literal; the arithmetic is that of ClosedLoop.control.
_JOINT_TEMPLATE = """\
# joint {j} of arm {a} (N = {n}): y = sat(rhu(θ·180/π·2^N))
s = th[{j}] * deg_per_rad * {scale!r}
if {ylo_f!r} <= s < {yhi_f!r}:
    y = floor(s)
    y += s - y >= 0.5
    y = {ylo} if y < {ylo} else {yhi} if y > {yhi} else y
elif s != s:
    raise FloatingPointError(f"the plant diverged (NaN) at sample {{n}}")
else:
    y = {yhi} if s > 0 else {ylo}
# E = YSP - Y; X0 = sat(rhu(kp_q (E - E_prev), N)); X1 = sat(rhu(ki_q E, N))
e = ysp[{j}] - y
x0 = ({kp} * (e - e{k}) + {half}) >> {n}
x0 = {xlo} if x0 < {xlo} else {xhi} if x0 > {xhi} else x0
x1 = ({ki} * e + {half}) >> {n}
x1 = {xlo} if x1 < {xlo} else {xhi} if x1 > {xhi} else x1
# VD = TSFIM(X0, X1) from the memo table; R = sat(VD + R_prev, vmin, vmax)
i1 = x1 + {off}
block = table{a}.get((x0 + {off}) * {stride} + (i1 >> {shift}))
if block is None:
    block = fill{a}(x0, x1)
v = block[i1 & {mask}] + r{k}
r{k} = {vmin} if v < {vmin} else {vmax} if v > {vmax} else v
e{k} = e
"""


def _compile_loop(loop: "ClosedLoop"):
    """The fused loop of :meth:`ClosedLoop.run`, specialised to the loop's plans.

    Python source is generated with every plan constant as a literal, the three joints of each
    arm written out and the controller registers held in local variables, then compiled: about
    a fifth faster than a generic loop over arms and joints. The arithmetic is the one of
    :meth:`ClosedLoop.control` (the tests compare both, and both against
    :func:`golden.fuzzypi.run3`).

    Returns
    -------
    callable
        ``advance(n0, samples, theta, state, rads_extend, raws_extend) -> (theta, state)``
        with ``theta`` the per-arm angle lists (rad) and ``state`` the (E_prev, R_prev) pairs.
    """
    env = {"floor": math.floor, "deg_per_rad": _DEG_PER_RAD, "arm_step": loop._arm.step,
           "asarray": np.array, "per": loop._per}
    regs = 3 * len(loop.resolutions)
    body = []
    torques = []
    for a, plans in enumerate(loop.plans):
        p, memo, n = plans[0].ipm, loop.memo[a], plans[0].n
        env[f"table{a}"], env[f"fill{a}"], env[f"ysp{a}"] = memo.table, memo.fill, loop._ysp[a]
        body.append(f"th = theta[{a}]\nysp = ysp{a}[seg]")
        for j, plan in enumerate(plans):
            body.append(_JOINT_TEMPLATE.format(
                a=a, j=j, k=3 * a + j, n=n, scale=2.0 ** n, ylo=p.y.min_int, yhi=p.y.max_int,
                ylo_f=p.y.min_int - 1.0, yhi_f=p.y.max_int + 1.0, kp=p.kp_q, ki=p.ki_q,
                half=1 << (n - 1), xlo=-(1 << n), xhi=(1 << n) - 1, off=1 << n,
                stride=memo._stride, shift=memo._shift, mask=memo._block - 1,
                vmin=plan.im.vmin_q, vmax=plan.im.vmax_q))
        rs = ", ".join(f"r{3 * a + j}" for j in range(3))
        body.append(f"if raws_extend is not None:\n    rads_extend(th)\n    raws_extend(({rs},))")
        lsb = 2.0 ** -n
        torques.append("(" + ", ".join(f"r{3 * a + j} * {lsb!r}" for j in range(3)) + ")")
    body.append("# θ(n+1): the plant step with r(n) held over it\n"
                f"theta = arm_step(asarray(({', '.join(torques)},))).tolist()")
    loop_body = "\n".join(body)
    source = "\n".join([
        "def advance(n0, samples, theta, state, rads_extend, raws_extend):",
        "    (" + ", ".join(f"(e{k}, r{k})" for k in range(regs)) + ",) = state",
        "    for n in range(n0, n0 + samples):",
        "        seg = n // per",
        "\n".join("        " + line if line else "" for line in loop_body.split("\n")),
        "    return theta, [" + ", ".join(f"(e{k}, r{k})" for k in range(regs)) + "]",
    ])
    exec(compile(source, "<golden.closed_loop compiled loop>", "exec"), env)
    return env["advance"]


class GoldenLoop:
    """The golden closed loop of one resolution N, one sample at a time, for an RTL in the loop.

    A cocotb test interleaves RTL samples with plant steps and compares torques bit for bit::

        loop = GoldenLoop(n=16)
        for _ in range(20000):
            ysp, y = loop.sensor()        # raw [sM.N] of joints 1..3 for sample n
            # ... drive the RTL with ysp, y (one valid sample), wait `latency` clocks
            r_gold = loop.control(ysp, y) # golden r(n), raw [sG.N]
            assert r_rtl == r_gold
            loop.apply(r_rtl)             # r(n) over the step n -> n+1

    The torques of :meth:`control` are those of :class:`ClosedLoop` (tested) and so those of
    ``python -m golden robot``. Latency: 0 samples (see the module docstring).

    Parameters
    ----------
    n : int
        Fractional bits N, 4..20.
    t : int
        Fractional bits T, 2..12.
    ts : float
        Sample period (s).
    """

    def __init__(self, *, n: int, t: int = T_BITS, ts: float = SAMPLE_PERIOD):
        self._loop = ClosedLoop(resolutions=(n,), t=t, ts=ts)

    @property
    def n(self) -> int:
        """Fractional bits N."""
        return self._loop.resolutions[0]

    @property
    def plans(self) -> tuple:
        """The three joint plans (joints 1, 2, 3)."""
        return self._loop.plans[0]

    @property
    def latency(self) -> int:
        """Samples from y(n) to r(n): 0."""
        return 0

    @property
    def sample(self) -> int:
        """Index n of the next sample."""
        return self._loop.sample

    @property
    def theta_deg(self) -> np.ndarray:
        """θ(n) in degrees, shape (3,)."""
        return self._loop.theta_deg[0]

    def reset(self) -> None:
        """Back to sample 0, arm at rest at θ = 0, controller registers 0."""
        self._loop.reset()

    def sensor(self) -> tuple:
        """``(ysp, y)`` of sample n: two tuples of 3 raw [sM.N] ints (joints 1, 2, 3)."""
        return self._loop.sensor()[0]

    def control(self, ysp, y) -> tuple:
        """Golden r(n) (3 raw [sG.N] ints) for sample n; advances the controller registers."""
        return self._loop.control(((tuple(ysp), tuple(y)),))[0]

    def apply(self, r) -> None:
        """Apply raw torques r(n) (3 ints, within the joint limits) over the step n -> n+1."""
        self._loop.apply((tuple(r),))

    def step(self) -> tuple:
        """Sensor, golden control and apply in one: returns r(n)."""
        return self._loop.step()[0]


class FloatLoop:
    """The closed loop of SPEC §6 with the float64 controller (:class:`FloatFuzzyPI`).

    No quantisation: y(n) = θ(n)·180/π, the exact set points, r(n) in N·m applied over the step
    n -> n+1; the gains and limits are float64. Latency: none. Cost per sample: one float64
    TS-FIM evaluation of the three joints and one plant step.

    Parameters
    ----------
    ts : float
        Sample period (s).
    """

    def __init__(self, *, ts: float = SAMPLE_PERIOD):
        self._per = samples_per_segment(ts=ts)
        self._ts = float(ts)
        self._total = SEGMENTS * self._per
        self._specs = joint_specs(n=16)      # N is not used by the float64 controller
        self._ctrl = FloatFuzzyPI(spec=self._specs)
        self._setpoints = np.array(SETPOINTS_DEG, dtype=np.float64).T
        self._arm = OmniArm(batch=1, ts=self._ts)
        self.reset()

    @property
    def ts(self) -> float:
        """Sample period (s)."""
        return self._ts

    @property
    def sample(self) -> int:
        """Index n of the next sample."""
        return self._n

    @property
    def specs(self) -> tuple:
        """The three joint specs."""
        return self._specs

    def reset(self) -> None:
        """Back to sample 0, at rest at θ = 0, controller state 0."""
        self._arm.reset()
        self._ctrl.reset()
        self._theta = self._arm.theta[0]
        self._n = 0

    def run(self, samples: int | None = None, *, record: bool = True) -> Trajectory | None:
        """Advance ``samples`` samples (default: to the end of the run); see :meth:`ClosedLoop.run`."""
        left = self._total - self._n
        if samples is None:
            samples = left
        samples = check_int("samples", samples, 0, left)
        degs = np.empty((samples, 1, 3))
        torque = np.empty((samples, 1, 3))
        step, ctrl = self._arm.step, self._ctrl.step
        theta, per, start = self._theta, self._per, self._n
        for i in range(samples):
            deg = theta * _DEG_PER_RAD
            r = ctrl(self._setpoints[(start + i) // per], deg)["r"]
            degs[i, 0] = deg
            torque[i, 0] = r
            theta = step(r[None, :])[0]
        self._theta = theta
        self._n = start + samples
        if not record:
            return None
        return Trajectory(labels=["float64"], theta_deg=degs, torque_nm=torque, r_raw=None,
                          start=start, ts=self._ts)


def segment_metrics(theta_deg, *, setpoints_deg=SETPOINTS_DEG, per_segment: int | None = None,
                    window: int | None = None, initial_deg=(0.0, 0.0, 0.0)) -> dict:
    """Error metrics per joint and segment of a run that starts at sample 0.

    The error is **set point minus angle** (the sign of the controller's e = ysp - y), in
    degrees, on the plant angle θ(n) (before the sensor's rounding) against the exact set point.

    - ``final_error_deg``: the error at the last sample of the segment.
    - ``rms_error_deg``: the root mean square of the error over the last ``window`` samples of
      the segment (0.5 s).
    - ``overshoot_deg``: the largest excursion past the segment's set point in the direction of
      its step, max(0, max_n s·(θ(n) − sp)) with s = sign(sp − previous set point) (the
      previous set point of segment 0 is the initial angle); 0 when the angle never passes the
      set point. Where the set point does not change (s = 0) there is no direction, and the
      value is the largest excursion either way, max_n |θ(n) − sp|.

    A segment the run does not reach gives None; a segment it reaches in part is measured on
    the samples it has (its last sample, its last ``window`` samples).

    Parameters
    ----------
    theta_deg : array_like, shape (samples, 3)
        θ(n) in degrees from sample 0.
    setpoints_deg : array_like, shape (3, segments)
        Set points, one row per joint (default :data:`golden.setpoints.SETPOINTS_DEG`).
    per_segment : int, optional
        Samples per segment (default: 2 s at t_s = 1e-5 s).
    window : int, optional
        Samples of the RMS window (default: 0.5 s at t_s = 1e-5 s).
    initial_deg : sequence of 3 float
        Angle at the start of the run, the "previous set point" of segment 0.

    Returns
    -------
    dict
        ``final_error_deg``, ``rms_error_deg``, ``overshoot_deg``: lists of 3 lists (joints)
        of one float (or None) per segment.
    """
    th = np.asarray(theta_deg, dtype=np.float64)
    if th.ndim != 2 or th.shape[1] != 3:
        raise ValueError(f"theta_deg must have shape (samples, 3), not {th.shape}")
    sp = np.asarray(setpoints_deg, dtype=np.float64)
    if sp.ndim != 2 or sp.shape[0] != 3:
        raise ValueError(f"setpoints_deg must have shape (3, segments), not {sp.shape}")
    if per_segment is None:
        per_segment = samples_per_segment()
    per_segment = check_int("per_segment", per_segment, 1, 1 << 40)
    if window is None:
        window = round(RMS_WINDOW_SECONDS / SAMPLE_PERIOD)
    window = check_int("window", window, 1, per_segment)
    init = np.asarray(initial_deg, dtype=np.float64)
    if init.shape != (3,):
        raise ValueError(f"initial_deg must hold 3 angles, not shape {init.shape}")
    segments = sp.shape[1]
    final = [[None] * segments for _ in range(3)]
    rms = [[None] * segments for _ in range(3)]
    over = [[None] * segments for _ in range(3)]
    for k in range(segments):
        part = th[k * per_segment:(k + 1) * per_segment]
        if part.shape[0] == 0:
            continue
        for j in range(3):
            err = sp[j, k] - part[:, j]
            final[j][k] = float(err[-1])
            tail = err[-window:]
            rms[j][k] = float(np.sqrt(np.mean(tail * tail)))
            prev = init[j] if k == 0 else sp[j, k - 1]
            s = np.sign(sp[j, k] - prev)
            past = -err                           # θ - sp
            if s == 0:
                over[j][k] = float(np.max(np.abs(past)))
            else:
                over[j][k] = float(max(0.0, np.max(s * past)))
    return {"final_error_deg": final, "rms_error_deg": rms, "overshoot_deg": over}


def _samples_for(duration, ts):
    if isinstance(duration, bool) or not isinstance(duration, (int, float, np.integer,
                                                               np.floating)):
        raise TypeError(f"duration must be a number of seconds, not {duration!r}")
    duration = float(duration)
    total = SEGMENTS * samples_per_segment(ts=ts)
    if not (math.isfinite(duration) and 0 < duration <= total * ts * (1 + 1e-12)):
        raise ValueError(f"duration must be in (0, {total * ts:g}] s, not {duration!r}")
    samples = round(duration / ts)
    if samples < 1 or abs(samples * ts - duration) > 1e-9 * max(duration, ts):
        raise ValueError(f"duration must be a whole number of samples of {ts:g} s, "
                         f"not {duration!r}")
    return min(samples, total)


def simulate(*, resolutions=(12, 14, 16), float64: bool = False, duration: float = 10.0,
             t: int = T_BITS, ts: float = SAMPLE_PERIOD, keep: bool = False) -> dict:
    """Run the closed loop and measure it (the ``python -m golden robot`` computation).

    The fixed-point resolutions run together in one :class:`ClosedLoop`; the float64 loop, if
    asked for, runs after it in its own :class:`FloatLoop` and is timed separately.

    Parameters
    ----------
    resolutions : sequence of int
        The N to run (may be empty when ``float64`` is set).
    float64 : bool
        Also run the float64 controller.
    duration : float
        Simulated seconds from t = 0, at most 10 and a whole number of samples.
    t : int
        Fractional bits T of the MF constants.
    ts : float
        Sample period (s).
    keep : bool
        Also return the trajectories (key ``"trajectories"``: label -> :class:`Trajectory`
        of that loop).

    Returns
    -------
    dict
        ``results``: label (``"12"``, ..., ``"float64"``) -> dict of the
        :func:`segment_metrics` lists plus ``wall_time_s`` and ``cpu_time_s`` of the loop that
        ran it (the fixed-point resolutions share one loop), ``loop`` (what that loop ran),
        ``samples`` and, for the fixed-point ones, ``tsfim_evaluated`` (samples computed by
        :func:`golden.tsfim.evaluate` to fill the memo table); ``trajectories`` if ``keep``.
    """
    if not isinstance(float64, bool):
        raise TypeError(f"float64 must be a bool, not {float64!r}")
    if isinstance(resolutions, (int, np.integer)) and not isinstance(resolutions, bool):
        resolutions = (resolutions,)
    res = tuple(resolutions)
    if res:
        res = _resolutions(res)
    if len(set(res)) != len(res):
        raise ValueError(f"resolutions must not repeat, not {list(res)}")
    if not res and not float64:
        raise ValueError("nothing to run: give resolutions, float64=True or both")
    samples = _samples_for(duration, ts)
    per = samples_per_segment(ts=ts)
    window = min(round(RMS_WINDOW_SECONDS / ts), per)
    results, trajectories = {}, {}
    runs = []
    if res:
        runs.append(("fixed", ClosedLoop(resolutions=res, t=t, ts=ts)))
    if float64:
        runs.append(("float64", FloatLoop(ts=ts)))
    for kind, loop in runs:
        t0, c0 = time.perf_counter(), time.process_time()
        traj = loop.run(samples)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        what = ("fixed point N = " + ", ".join(map(str, res)) + " in one loop"
                if kind == "fixed" else "float64 controller")
        for a, label in enumerate(traj.labels):
            m = segment_metrics(traj.theta_deg[:, a, :], per_segment=per, window=window)
            m.update(wall_time_s=wall, cpu_time_s=cpu, loop=what, samples=samples)
            if kind == "fixed":
                m["tsfim_evaluated"] = loop.memo[a].evaluated
            results[label] = m
            trajectories[label] = traj
    out = {"results": results}
    if keep:
        out["trajectories"] = trajectories
    return out
