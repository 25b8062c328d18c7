"""The closed-loop validation of docs/spec.md §6 (paper §6.2): three Fuzzy-PI controllers drive the arm.

One controller per joint (:mod:`golden.scenario`: the paper's controller of docs/spec.md §3, Kp = 2000,
Ki = 0.1, the per-joint torque limits) closes the loop around the Omni-class arm of
:mod:`golden.plant`, sample period t_s = 1e-5 s, 10 s, the set points of
:mod:`golden.setpoints`, starting at rest at θ = 0. The metrics are in :mod:`golden.metrics`.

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

The float64 loop (:class:`FloatLoop`) runs the float64 controller of docs/spec.md §2 (the arithmetic
of :class:`golden.general.reference.FloatFuzzyPI`, per sample) with no quantisation anywhere:
y(n) = θ(n)·180/π, the exact set point, r(n) applied as it is.

One plain loop. Each arm runs alone (an arm's trajectory does not depend on the others), in one
loop over its samples compiled with numba (:mod:`golden.loop_kernels`), which calls the
controller arithmetic written once in :mod:`golden.fuzzypi`, the plant step
:func:`golden.plant.step_arm` and the TS-FIM memo of :mod:`golden.tsfim_memo`, whose every VD
is computed by the golden model :func:`golden.general.model.evaluate` (the joints' v1
controllers in their general form, :func:`golden.scenario.joint_plans`): when the loop meets a block of (X0, X1) not
computed yet it returns, Python fills the block, and the loop goes on from the same sample.
X0 = sat(2000·ED) takes few values and X1 changes slowly, so few blocks are needed. The
sample-by-sample interface (:meth:`ClosedLoop.sensor`, :meth:`~ClosedLoop.control`,
:meth:`~ClosedLoop.apply`) runs the same functions uncompiled
(:class:`golden.fuzzypi.FuzzyPIStepper`); the tests check both against
:func:`golden.fuzzypi.run3`.
"""

from __future__ import annotations

import math
import operator
import time

import numpy as np

from .fuzzypi import FuzzyPIStepper
from .loop_kernels import DIVERGED, MISSED, grid_tables, run_fixed, run_float, to_raw
from .metrics import segment_metrics
from .plant import SAMPLE_PERIOD, arm_constants, step_arm
from .quantise import to_fixed
from .scenario import RMS_WINDOW_SECONDS, T_BITS, joint_plans, joint_systems
from .setpoints import SEGMENTS, SETPOINTS_DEG, samples_per_segment
from .tsfim_memo import MemoTSFIM
from .validate import check_int

__all__ = [
    "degrees_to_raw",
    "Trajectory",
    "ClosedLoop",
    "GoldenLoop",
    "FloatLoop",
    "simulate",
]

#: Degrees per radian, as in :func:`golden.plant.sensor_degrees`.
_DEG_PER_RAD = 180.0 / math.pi


def _resolutions(resolutions, *, empty: bool = False) -> tuple:
    """The N of each arm: one int or a sequence of ints 4..20, none repeated."""
    if isinstance(resolutions, (int, np.integer)) and not isinstance(resolutions, bool):
        resolutions = (resolutions,)
    if not isinstance(resolutions, (tuple, list, range)):
        raise TypeError(f"resolutions must be a sequence of integers N, not {resolutions!r}")
    res = tuple(check_int("N", n, 4, 20) for n in resolutions)
    if not (res or empty):
        raise ValueError("resolutions must hold at least one N")
    if len(set(res)) != len(res):
        raise ValueError(f"resolutions must not repeat, not {list(res)}")
    return res


def degrees_to_raw(deg: float, *, lo: int, hi: int, scale: float) -> int:
    """One angle in degrees to raw [sM.N]: round half up, then saturate to [lo, hi].

    The same operation as :func:`golden.quantise.to_fixed` on one Python float (``scale`` =
    2^N, an exact scaling; the rounding is done on the exact scaled value). The compiled loop
    calls the same function.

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
    if deg != deg:
        raise ValueError(f"deg must be a finite angle, not {deg!r}")
    return int(to_raw(float(deg), lo, hi, float(scale)))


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


class ClosedLoop:
    """The bit-exact closed loop of docs/spec.md §6 for one or more resolutions N, run side by side.

    Each resolution drives its own arm (:func:`golden.plant.step_arm`) with three Fuzzy-PI
    controllers of :func:`golden.fuzzypi.run`'s arithmetic (paper §3, docs/spec.md §2; TS-FIM by one
    :class:`golden.tsfim_memo.MemoTSFIM` per resolution, shared by its joints)::

        E = YSP - Y,  ED = E - E_prev,  X0 = sat(rhu(Kp ED, N)),  X1 = sat(rhu(Ki E, N))
        R = sat(TSFIM(X0, X1) + R_prev, vmin, vmax),  τ = R·2^-N

    Latency: none; r(n) from y(n) is applied over the step n -> n+1 (module docstring). Cost per
    sample and arm: one plant step and, per joint, a few integer operations and a table
    look-up.

    The loop can be advanced sample by sample (:meth:`sensor`, :meth:`control`, :meth:`apply`,
    for an RTL in the loop) or many samples at a time (:meth:`run`, the same functions
    compiled, :func:`golden.loop_kernels.run_fixed`).

    Parameters
    ----------
    resolutions : int or sequence of int
        The N of each arm, 4..20.
    t : int
        Fractional bits T of the MF constants, 2..12.
    ts : float
        Sample period (s); it must divide the 2-s segments into whole samples.
    block : int, optional
        Block size of the :class:`~golden.tsfim_memo.MemoTSFIM` tables (default: theirs).
    """

    def __init__(self, *, resolutions=(12, 14, 16), t: int = T_BITS,
                 ts: float = SAMPLE_PERIOD, block: int | None = None):
        self._res = _resolutions(resolutions)
        self._t = check_int("t", t, 2, 12)
        self._per = samples_per_segment(ts=ts)
        self._ts = float(ts)
        self._total = SEGMENTS * self._per
        # the golden model's plans of the joints (the v1 controllers in their general form)
        self._plans = tuple(joint_plans(n=n, t=self._t) for n in self._res)
        for plans in self._plans:       # the three joints share IPM and TS-FIM: only limits differ
            if len({(p.ipm, p.tsfim) for p in plans}) != 1:
                raise ValueError("the three joint controllers must share one IPM and one "
                                 "TS-FIM plan")
            # the compiled loop computes X = sat(rhu(k·v, N)) and U = VD (the paper's scales)
            p = plans[0]
            if (p.ipm.x0_gain.shift, p.ipm.x1_gain.shift, p.im.u_shift, p.im.u_offset) \
                    != (p.n, p.n, 0, 0):
                raise ValueError("the closed loop needs controllers whose inputs and output "
                                 "have centre 0 and scale 1")
        self._memo = tuple(MemoTSFIM(plan=p[0].tsfim, block=block) for p in self._plans)
        self._ctrl = tuple(tuple(FuzzyPIStepper(plan=plan, tsfim=memo) for plan in plans)
                           for plans, memo in zip(self._plans, self._memo))
        setpoints = np.array(SETPOINTS_DEG, dtype=np.float64).T          # (segment, joint)
        self._ysp = tuple(to_fixed(setpoints, p[0].ipm.y) for p in self._plans)
        self._k = arm_constants(ts=self._ts)
        self._x = np.zeros((len(self._res), 6))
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
        """Per arm, its :class:`~golden.tsfim_memo.MemoTSFIM`."""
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
    def total(self) -> int:
        """Samples of the whole 10-s run."""
        return self._total

    @property
    def theta_deg(self) -> np.ndarray:
        """θ(n) in degrees, shape (arms, 3)."""
        return self._x[:, :3] * _DEG_PER_RAD

    @property
    def registers(self) -> tuple:
        """Per arm and joint, the controller registers (E_prev, R_prev), raw integers."""
        return tuple(tuple((c.state.e_prev, c.state.r_prev) for c in arm)
                     for arm in self._ctrl)

    # -- sample by sample -----------------------------------------------------------------

    def reset(self) -> None:
        """Back to sample 0: arms at rest at θ = 0, every controller register 0."""
        self._x[:] = 0.0
        for arm in self._ctrl:
            for c in arm:
                c.reset()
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
                                     scale=scale) for th in self._x[a, :3].tolist())
            out.append((tuple(self._ysp[a][seg].tolist()), y))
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
        for arm, (ysp, y) in zip(self._ctrl, sensed):
            for c, ys, yy in zip(arm, ysp, y):       # check every joint before any advances
                fmt = c.plan.ipm.y
                if not (fmt.min_int <= ys <= fmt.max_int and fmt.min_int <= yy <= fmt.max_int):
                    raise ValueError(f"ysp and y must be raw {fmt} in [{fmt.min_int}, "
                                     f"{fmt.max_int}], not {ys}, {yy}")
        for arm, (ysp, y) in zip(self._ctrl, sensed):
            out.append(tuple(c.step(ys, yy) for c, ys, yy in zip(arm, ysp, y)))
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
        for a, plans in enumerate(self._plans):
            for j, plan in enumerate(plans):
                if not plan.im.vmin_q <= r[a][j] <= plan.im.vmax_q:
                    raise ValueError(f"r[{a}][{j}] must be in [{plan.im.vmin_q}, "
                                     f"{plan.im.vmax_q}] (joint {j + 1} limits), "
                                     f"not {r[a][j]}")
        for a, plans in enumerate(self._plans):
            lsb = 2.0 ** -plans[0].n
            step_arm(self._k, self._x[a], *(v * lsb for v in r[a]))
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

        The same arithmetic as :meth:`step`, compiled (:func:`golden.loop_kernels.run_fixed`), one arm after the
        other.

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
        rows = samples if record else 0
        degs = np.zeros((len(self._res), rows, 3))
        raws = np.zeros((len(self._res), rows, 3), dtype=np.int64)
        start = self._n
        for a in range(len(self._res)):
            self._run_arm(a, samples, degs[a], raws[a])
        self._n += samples
        if not record:
            return None
        lsb = np.array([2.0 ** -n for n in self._res])[None, :, None]
        r_raw = raws.transpose(1, 0, 2)
        return Trajectory(labels=[str(n) for n in self._res],
                          theta_deg=degs.transpose(1, 0, 2), torque_nm=r_raw * lsb,
                          r_raw=r_raw, start=start, ts=self._ts)

    def _run_arm(self, a, samples, degs, raws):
        plan, memo, ctrl = self._plans[a][0], self._memo[a], self._ctrl[a]
        p, fmt, n = plan.ipm, plan.ipm.y, plan.n
        vmin = np.array([c.plan.im.vmin_q for c in ctrl], dtype=np.int64)
        vmax = np.array([c.plan.im.vmax_q for c in ctrl], dtype=np.int64)
        regs = np.array([(c.state.e_prev, c.state.r_prev) for c in ctrl], dtype=np.int64)
        done = 0
        while done < samples:
            record = slice(done, None) if degs.shape[0] else slice(0, 0)
            step, status, x0, x1 = run_fixed(
                self._n + done, samples - done, self._per, self._ysp[a], fmt.min_int,
                fmt.max_int, 2.0 ** n, p.kp_q, p.ki_q, n, vmin, vmax, 2.0 ** -n,
                *memo.arrays, regs, self._k, self._x[a], degs[record], raws[record])
            done += step
            if status == MISSED:
                memo.fill(x0, x1)
            elif status == DIVERGED:
                raise FloatingPointError(f"the plant diverged (NaN) at sample "
                                         f"{self._n + done}")
        for c, (e, r) in zip(ctrl, regs.tolist()):
            c.state.e_prev, c.state.r_prev = e, r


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
    """The closed loop of docs/spec.md §6 with the float64 controller of docs/spec.md §2.

    No quantisation: y(n) = θ(n)·180/π, the exact set points, r(n) in N·m applied over the step
    n -> n+1; the gains and limits are float64. The controller is the arithmetic of
    :class:`golden.general.reference.FloatFuzzyPI` per sample, compiled
    (:func:`golden.loop_kernels.run_float`: the same operations in the same order, so the same
    bits; the tests compare the two). Latency: none. Cost per sample: per joint the
    memberships of both inputs and every rule, and one plant step.

    Parameters
    ----------
    ts : float
        Sample period (s).
    """

    def __init__(self, *, ts: float = SAMPLE_PERIOD):
        self._per = samples_per_segment(ts=ts)
        self._ts = float(ts)
        self._total = SEGMENTS * self._per
        self._systems = joint_systems(n=16)  # N is not used by the float64 controller
        if len(set(self._systems)) != 1:
            raise ValueError("the three joint controllers must share one TS-FIM")
        self._gains = tuple(np.array([float(s.fuzzypi[key]) for s in self._systems])
                            for key in ("kp", "ki", "vmin", "vmax"))
        self._tsfim = grid_tables(self._systems[0])
        self._setpoints = np.array(SETPOINTS_DEG, dtype=np.float64).T
        self._k = arm_constants(ts=self._ts)
        self._x = np.zeros(6)
        self._regs = np.zeros((3, 2))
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
    def systems(self) -> tuple:
        """The three joint controllers as systems (each with its ``fuzzypi`` table)."""
        return self._systems

    @property
    def registers(self) -> tuple:
        """Per joint, the controller state (e_prev, r_prev)."""
        return tuple(map(tuple, self._regs.tolist()))

    def reset(self) -> None:
        """Back to sample 0, at rest at θ = 0, controller state 0."""
        self._x[:] = 0.0
        self._regs[:] = 0.0
        self._n = 0

    def run(self, samples: int | None = None, *, record: bool = True) -> Trajectory | None:
        """Advance ``samples`` samples (default: to the end of the run); see :meth:`ClosedLoop.run`."""
        left = self._total - self._n
        if samples is None:
            samples = left
        samples = check_int("samples", samples, 0, left)
        degs = np.empty((samples, 3))
        torque = np.empty((samples, 3))
        start = self._n
        run_float(start, samples, self._per, self._setpoints, *self._gains, *self._tsfim,
                   self._regs, self._k, self._x, degs, torque)
        self._n = start + samples
        if not record:
            return None
        return Trajectory(labels=["float64"], theta_deg=degs[:, None, :],
                          torque_nm=torque[:, None, :], r_raw=None, start=start, ts=self._ts)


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
        :func:`golden.general.model.evaluate` to fill the memo table); ``trajectories`` if ``keep``.
    """
    if not isinstance(float64, bool):
        raise TypeError(f"float64 must be a bool, not {float64!r}")
    res = _resolutions(resolutions, empty=True)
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
