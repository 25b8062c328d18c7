"""Bit-exact sample-level model of the Fuzzy-PI controller: IPM, TS-FIM, IM (paper §3, §4.1, §4.3).

Per valid sample, on the raw integers of the width plan (``docs/numerics.md`` §IPM, §IM)::

    E  = YSP - Y                                  [s(M+1).N]
    ED = E - E_prev                               [s(M+2).N]
    X0 = sat(rhu(kp_q ED, N), -2^N, 2^N - 1)      [sV.N]
    X1 = sat(rhu(ki_q E,  N), -2^N, 2^N - 1)      [sV.N]
    VD = TSFIM(X0, X1)                            (golden.general.model)
    V  = VD + R_prev
    R  = sat(V, vmin_q, vmax_q)                   [sG.N]

E_prev and R_prev are the E and R of the previous *valid* sample (0 after reset). The TS-FIM is
the one golden model, :func:`golden.general.model.evaluate`, of a
:class:`golden.plan.GeneralControllerPlan` (of a v1 file's system,
:func:`golden.general.convert.load_controller`, memoised by
:func:`golden.general.convert.controller_system_plan`). On an invalid
sample nothing advances and every output holds the value of the last valid sample.

The IPM gain and the IM accumulator are written once, for one sample on plain integers
(:func:`gain_sat`, :func:`im_sample`): :func:`run` maps them over its samples,
:class:`FuzzyPIStepper` calls them per sample, and the compiled closed loop of
:mod:`golden.closed_loop` compiles these same functions.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass

import numpy as np

from .general.model import evaluate_pair
from .plan import GeneralControllerPlan, IMPlan, IPMPlan
from .quantise import check_raw
from .tsfim_memo import MemoTSFIM

__all__ = ["RUN_KEYS", "FuzzyPIState", "gain_sat", "im_sample", "ipm", "im", "run", "run3",
           "FuzzyPIStepper", "system_plan", "ChannelsState", "run_channels", "channel_stream"]

#: Keys of the dictionary returned by :func:`run` and :func:`run3`.
RUN_KEYS = ("valid", "e", "ed", "x0", "x1", "vd", "v", "r")


@dataclass
class FuzzyPIState:
    """The two registers of the controller: E of the last valid sample and R (raw integers)."""

    e_prev: int = 0
    r_prev: int = 0


def gain_sat(k, v, n, shift=-1):
    """One IPM gain: ``sat(rhu(k v, s), -2^N, 2^N - 1)`` for integers ``k >= 0``, ``v`` and
    ``s = shift`` (N when ``shift`` < 0, the default).

    ``v`` is first clipped to the range beyond which the result saturates anyway (the map is
    monotonic in ``v``), so the product stays below 2^(N+s+2) + k: exact in int64 as in Python
    integers. X0 = ``gain_sat(kp_q, ED, N)``, X1 = ``gain_sat(ki_q, E, N)`` (the paper's
    inputs; a general system's scales change ``k`` and ``s``, :func:`golden.plan.ipm_plan`).
    """
    if k == 0:
        return 0
    s = n if shift < 0 else shift
    bound = (1 << (n + s + 1)) // k + 1
    v = -bound if v < -bound else bound if v > bound else v
    x = (k * v + ((1 << (s - 1)) if s else 0)) >> s
    lo, hi = -(1 << n), (1 << n) - 1
    return lo if x < lo else hi if x > hi else x


def im_sample(vd, r_prev, vmin, vmax):
    """One IM step: ``(V, R)`` with ``V = VD + R_prev`` and ``R = sat(V, vmin, vmax)``."""
    v = vd + r_prev
    return v, (vmin if v < vmin else vmax if v > vmax else v)


def ipm(plan: IPMPlan, e, ed):
    """IPM outputs ``(X0, X1)`` from the error ``E`` and its difference ``ED`` (raw integers)."""
    if not isinstance(plan, IPMPlan):
        raise TypeError(f"plan must be an IPMPlan, not {plan!r}")
    g0, g1, n = plan.x0_gain, plan.x1_gain, plan.n
    x0 = [gain_sat(g0.k, d, n, g0.shift) for d in np.asarray(ed, dtype=np.int64).tolist()]
    x1 = [gain_sat(g1.k, d, n, g1.shift) for d in np.asarray(e, dtype=np.int64).tolist()]
    return np.array(x0, dtype=np.int64), np.array(x1, dtype=np.int64)


def im(plan: IMPlan, vd, r_prev: int = 0):
    """IM over a sequence of valid samples: ``(V, R)`` with ``U = (VD << u_shift) + u_offset``
    (``U = VD`` for the paper's machine) and ``R = sat(U + R_prev, vmin, vmax)``.

    The accumulator holds the saturated value, so the recursion is sequential.
    """
    if not isinstance(plan, IMPlan):
        raise TypeError(f"plan must be an IMPlan, not {plan!r}")
    lo, hi = plan.vmin_q, plan.vmax_q
    sh, off = plan.u_shift, plan.u_offset
    r = operator.index(r_prev)
    vs, rs = [], []
    for d in np.asarray(vd, dtype=np.int64).tolist():
        v, r = im_sample((d << sh) + off, r, lo, hi)
        vs.append(v)
        rs.append(r)
    return np.array(vs, dtype=np.int64), np.array(rs, dtype=np.int64)


def _valid_mask(valid, shape):
    if valid is None:
        return np.ones(shape, dtype=bool)
    v = np.asarray(valid)
    if v.dtype.kind not in "biu":
        raise TypeError(f"valid must be booleans (or 0/1), not an array of {v.dtype}")
    if v.dtype.kind != "b" and v.size and not np.isin(v, (0, 1)).all():
        raise ValueError("valid must hold only 0/1 or booleans")
    if v.shape != shape:
        raise ValueError(f"valid must have shape {shape}, not {v.shape}")
    return v.astype(bool)


def system_plan(plan) -> GeneralControllerPlan:
    """``plan`` when it is a :class:`GeneralControllerPlan` (the plan the golden model runs),
    else TypeError.

    Parameters
    ----------
    plan : GeneralControllerPlan
        ``golden.general.plan.make_system_plan(system)`` (memoised:
        ``golden.general.convert.controller_system_plan(system)``).
    """
    if isinstance(plan, GeneralControllerPlan):
        return plan
    raise TypeError(f"plan must be a GeneralControllerPlan (golden.general.plan.make_system_plan"
                    f" of a system), "
                    f"not {plan!r}")


def run(plan, ysp, y, valid=None, *, state: FuzzyPIState | None = None,
        divider: str = "binary32") -> dict:
    """Run one Fuzzy-PI controller over a sequence of samples.

    Parameters
    ----------
    plan : GeneralControllerPlan
        ``golden.general.plan.make_system_plan(system)`` for a general system with two inputs
        and one output (its TS-FIM is ``golden.general.model.evaluate``, its output's scale in
        the IM's U; docs/fuzzypi.md, "A general system"), or
        its memoised ``golden.general.convert.controller_system_plan(system)`` (a v1 file's
        system: ``golden.general.convert.load_controller``).
    ysp, y : array_like of int, shape (S,)
        Raw ``[sM.N]`` set points and sensor values.
    valid : array_like of bool, shape (S,), optional
        Sample strobe; default all valid. The state advances only on valid samples.
    state : FuzzyPIState, optional
        Registers to start from (default: after reset, all 0). Updated in place, so
        consecutive calls continue one run.
    divider : str, optional
        Divider of the TS-FIM, ``"binary32"`` (default) or ``"fixed"`` (:mod:`golden.quotient`).

    Returns
    -------
    dict of numpy.ndarray, shape (S,)
        ``valid`` and the int64 signals ``e``, ``ed``, ``x0``, ``x1``, ``vd``, ``v``, ``r``.
        On an invalid sample each signal holds its value of the last valid sample (before the
        first one: ``e = E_prev``, ``v = r = R_prev``, the others 0).
    """
    plan = system_plan(plan)
    if state is None:
        state = FuzzyPIState()
    elif not isinstance(state, FuzzyPIState):
        raise TypeError(f"state must be a FuzzyPIState, not {state!r}")
    p = plan.ipm
    ysp = check_raw("ysp", ysp, p.y)
    y = check_raw("y", y, p.y)
    if ysp.ndim != 1 or ysp.shape != y.shape:
        raise ValueError(f"ysp and y must be 1-D of the same length, not {ysp.shape} and "
                         f"{y.shape}")
    ok = _valid_mask(valid, ysp.shape)
    idx = np.flatnonzero(ok)
    # IPM on the valid samples: E = YSP - Y, ED = E - E_prev
    e_v = ysp[idx] - y[idx]
    e_prev = np.concatenate([[state.e_prev], e_v[:-1]]).astype(np.int64)
    ed_v = e_v - e_prev
    x0_v, x1_v = ipm(p, e_v, ed_v)
    vd_v = evaluate_pair(plan.tsfim, x0_v, x1_v, divider=divider)
    v_v, r_v = im(plan.im, vd_v, state.r_prev)
    # hold on invalid samples: each sample shows the last valid one at or before it
    last = np.cumsum(ok) - 1
    before = last < 0
    pick = np.maximum(last, 0)
    init = {"e": state.e_prev, "ed": 0, "x0": 0, "x1": 0, "vd": 0,
            "v": state.r_prev, "r": state.r_prev}
    out = {"valid": ok}
    for key, arr in (("e", e_v), ("ed", ed_v), ("x0", x0_v), ("x1", x1_v), ("vd", vd_v),
                     ("v", v_v), ("r", r_v)):
        held = arr[pick] if arr.size else np.zeros(ok.shape, dtype=np.int64)
        out[key] = np.where(before, init[key], held).astype(np.int64)
    if idx.size:
        state.e_prev = int(e_v[-1])
        state.r_prev = int(r_v[-1])
    return out


def run3(plans, ysp, y, valid=None, *, states=None, divider: str = "binary32") -> dict:
    """Three independent Fuzzy-PI controllers, one per joint (docs/spec.md §6).

    Parameters
    ----------
    plans : sequence of 3 GeneralControllerPlan
        One plan per joint (they may differ, e.g. in vmin/vmax).
    ysp, y : array_like of int, shape (S, 3)
        Raw ``[sM.N]`` set points and sensor values, column j for joint j.
    valid : array_like of bool, shape (S,) or (S, 3), optional
        One strobe for all joints, or one per joint. Default all valid.
    states : sequence of 3 FuzzyPIState, optional
        Registers per joint, updated in place.
    divider : str, optional
        Divider of the TS-FIMs (see :func:`run`).

    Returns
    -------
    dict of numpy.ndarray, shape (S, 3)
        The keys of :func:`run`, column j for joint j.
    """
    plans = tuple(plans)
    if len(plans) != 3:
        raise ValueError(f"plans must hold 3 GeneralControllerPlans (one per joint), not "
                         f"{len(plans)}")
    ysp = np.asarray(ysp)
    y = np.asarray(y)
    if ysp.ndim != 2 or ysp.shape[1] != 3 or ysp.shape != y.shape:
        raise ValueError(f"ysp and y must have shape (S, 3), not {ysp.shape} and {y.shape}")
    if valid is not None:
        valid = np.asarray(valid)
        if valid.shape == (ysp.shape[0],):
            valid = np.repeat(valid[:, None], 3, axis=1)
        elif valid.shape != ysp.shape:
            raise ValueError(f"valid must have shape ({ysp.shape[0]},) or {ysp.shape}, "
                             f"not {valid.shape}")
    if states is None:
        states = [FuzzyPIState() for _ in range(3)]
    states = list(states)
    if len(states) != 3:
        raise ValueError(f"states must hold 3 FuzzyPIState, not {len(states)}")
    cols = [run(plans[j], ysp[:, j], y[:, j], None if valid is None else valid[:, j],
                state=states[j], divider=divider) for j in range(3)]
    return {k: np.stack([c[k] for c in cols], axis=1) for k in RUN_KEYS}


class FuzzyPIStepper:
    """One Fuzzy-PI controller advanced one sample at a time (for closed-loop simulation).

    The arithmetic of :func:`run` (:func:`gain_sat`, :func:`im_sample`) in Python integers,
    with the golden TS-FIM memoised per sample (:class:`golden.tsfim_memo.MemoTSFIM`); the tests
    check that both agree sample for sample. Latency: none (a model). Cost per valid sample: a
    few integer operations and one TS-FIM look-up.

    Parameters
    ----------
    plan : GeneralControllerPlan
        As in :func:`run`.
    state : FuzzyPIState, optional
        Registers to start from (default: after reset). Updated in place.
    tsfim : MemoTSFIM, optional
        VD(X0, X1) of the plan's system (default: a new one with the paper's divider and
        blocks of 16); one memo may be shared by the joints of a closed loop, where few
        (X0, X1) recur.
    """

    def __init__(self, *, plan, state: FuzzyPIState | None = None, tsfim=None):
        gplan = system_plan(plan)
        if state is not None and not isinstance(state, FuzzyPIState):
            raise TypeError(f"state must be a FuzzyPIState, not {state!r}")
        if tsfim is None:
            # small blocks: a lone controller's (X0, X1) wander, few samples share a block
            tsfim = MemoTSFIM(plan=gplan.tsfim, block=min(16, 2 << gplan.n))
        elif not isinstance(tsfim, MemoTSFIM) or tsfim.plan != gplan.tsfim:
            raise ValueError(f"tsfim must be a MemoTSFIM of this plan's system, not {tsfim!r}")
        self._plan = plan
        self._state = FuzzyPIState() if state is None else state
        self._tsfim = tsfim
        p = gplan.ipm
        self._n = p.n
        self._g0, self._g1 = p.x0_gain, p.x1_gain
        self._y_lo, self._y_hi = p.y.min_int, p.y.max_int
        self._im = gplan.im
        self._last = {"e": self._state.e_prev, "ed": 0, "x0": 0, "x1": 0, "vd": 0,
                      "v": self._state.r_prev, "r": self._state.r_prev}

    @property
    def plan(self):
        """The plan given (a GeneralControllerPlan)."""
        return self._plan

    @property
    def tsfim(self):
        """The per-sample TS-FIM, VD(X0, X1)."""
        return self._tsfim

    @property
    def state(self) -> FuzzyPIState:
        """The registers (E_prev, R_prev)."""
        return self._state

    @property
    def signals(self) -> dict:
        """``e, ed, x0, x1, vd, v, r`` of the last valid sample (raw integers)."""
        return dict(self._last)

    def reset(self):
        """Clear the registers (E_prev = R_prev = 0)."""
        self._state.e_prev = self._state.r_prev = 0
        self._last = {"e": 0, "ed": 0, "x0": 0, "x1": 0, "vd": 0, "v": 0, "r": 0}

    def step(self, ysp: int, y: int, valid: bool = True) -> int:
        """Present one sample (raw ``[sM.N]`` integers); returns R (held when not valid)."""
        if not valid:
            return self._state.r_prev
        ysp, y = operator.index(ysp), operator.index(y)
        if not (self._y_lo <= ysp <= self._y_hi and self._y_lo <= y <= self._y_hi):
            raise ValueError(f"ysp and y must be raw {self._plan.ipm.y} in [{self._y_lo}, "
                             f"{self._y_hi}], not {ysp}, {y}")
        st, g0, g1, im = self._state, self._g0, self._g1, self._im
        e = ysp - y
        ed = e - st.e_prev
        x0 = gain_sat(g0.k, ed, self._n, g0.shift)
        x1 = gain_sat(g1.k, e, self._n, g1.shift)
        vd = self._tsfim(x0, x1)
        v, r = im_sample((vd << im.u_shift) + im.u_offset, st.r_prev, im.vmin_q, im.vmax_q)
        st.e_prev, st.r_prev = e, r
        self._last = {"e": e, "ed": ed, "x0": x0, "x1": x1, "vd": vd, "v": v, "r": r}
        return r


@dataclass
class ChannelsState:
    """The state of C time-multiplexed controllers (:func:`run_channels`): one
    :class:`FuzzyPIState` per channel and the channel and R of the last result (what the
    hardware's ``out_ch`` and ``r`` hold)."""

    channels: list
    last_ch: int = 0
    last_r: int = 0

    @classmethod
    def reset(cls, count: int) -> "ChannelsState":
        """``count`` channels after reset: every register 0."""
        return cls([FuzzyPIState() for _ in range(count)])


def run_channels(plan, ch, ysp, y, valid=None, *, channels: int,
                 state: ChannelsState | None = None, divider: str = "binary32") -> dict:
    """C independent Fuzzy-PI controllers fed one tagged sample stream (``--channels C``).

    Sample ``i`` belongs to channel ``ch[i]``; each channel is the one-channel controller,
    :func:`run` on its own samples with its own :class:`FuzzyPIState`, so the order in which
    the channels come (repeats, round-robin, random, gaps) changes nothing but the order of
    the results. A valid sample whose ``ch`` is not below ``channels`` is ignored, as the
    hardware ignores it (docs/channels.md).

    Parameters
    ----------
    plan : GeneralControllerPlan or sequence of C GeneralControllerPlan
        As in :func:`run`: one for all channels, or one per channel, channel 0 first (each
        channel then runs on its own constants, e.g. its own vmin, vmax from
        ``[[fuzzypi.channels]]``: :func:`golden.general.plan.make_channel_plans`).
    ch, ysp, y : array_like of int, shape (S,)
        Channel numbers and raw ``[sM.N]`` samples.
    valid : array_like of bool, shape (S,), optional
        Sample strobe; default all valid.
    channels : int
        C.
    state : ChannelsState, optional
        Start from it (default: after reset); updated in place.
    divider : str, optional
        As in :func:`run`.

    Returns
    -------
    dict of numpy.ndarray, shape (S,)
        ``valid`` (the samples that are taken: valid and ``ch < channels``), ``ch`` and ``r``:
        the channel and the R of the last taken sample at or before each one (held between
        results; before the first, ``state.last_ch`` and ``state.last_r``).
    """
    channels = operator.index(channels)
    if channels < 1:
        raise ValueError(f"channels must be at least 1, not {channels}")
    if isinstance(plan, (tuple, list)):
        if len(plan) != channels:
            raise ValueError(f"plan must be one GeneralControllerPlan or one per channel "
                             f"({channels}), not {len(plan)}")
        plans = tuple(system_plan(p) for p in plan)
    else:
        plans = (system_plan(plan),) * channels
    if state is None:
        state = ChannelsState.reset(channels)
    elif not isinstance(state, ChannelsState) or len(state.channels) != channels:
        raise TypeError(f"state must be a ChannelsState of {channels} channels, not {state!r}")
    ch = np.asarray(ch, dtype=np.int64)
    ysp = np.asarray(ysp, dtype=np.int64)
    y = np.asarray(y, dtype=np.int64)
    if ch.ndim != 1 or ch.shape != ysp.shape or ch.shape != y.shape:
        raise ValueError(f"ch, ysp and y must be 1-D of the same length, not {ch.shape}, "
                         f"{ysp.shape} and {y.shape}")
    ok = _valid_mask(valid, ch.shape) & (ch >= 0) & (ch < channels)
    r = np.zeros(ch.shape, dtype=np.int64)
    taken = ch[ok]
    order = np.argsort(taken, kind="stable")
    idx = np.flatnonzero(ok)[order]
    bounds = np.flatnonzero(np.diff(taken[order])) + 1
    for group in np.split(idx, bounds) if idx.size else ():
        # one channel's samples, in their order: the one-channel controller on its own state
        c = int(ch[group[0]])
        out = run(plans[c], ysp[group], y[group], state=state.channels[c], divider=divider)
        r[group] = out["r"]
    last = np.cumsum(ok) - 1
    pick = np.flatnonzero(ok)[np.maximum(last, 0)] if idx.size else np.zeros(0, np.int64)
    before = last < 0
    held_ch = np.where(before, state.last_ch, ch[pick] if idx.size else 0).astype(np.int64)
    held_r = np.where(before, state.last_r, r[pick] if idx.size else 0).astype(np.int64)
    if idx.size:
        state.last_ch, state.last_r = int(held_ch[-1]), int(held_r[-1])
    return {"valid": ok, "ch": held_ch, "r": held_r}


def channel_stream(plan, samples, *, channels: int, state: ChannelsState | None = None,
                   divider: str = "binary32") -> list:
    """The results of a stream of tagged samples: ``[(channel, r), ...]`` for
    ``samples = [(channel, ysp, y), ...]``, one per sample in their order
    (:func:`run_channels`, ``plan`` one or one per channel; a sample of a channel not below ``channels`` gives none)."""
    samples = list(samples)
    if not samples:
        return []
    ch, ysp, y = (np.array(col, dtype=np.int64) for col in zip(*samples))
    out = run_channels(plan, ch, ysp, y, channels=channels, state=state, divider=divider)
    keep = out["valid"]
    return list(zip(out["ch"][keep].tolist(), out["r"][keep].tolist()))
