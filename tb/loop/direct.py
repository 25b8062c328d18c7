"""RTL in the loop without cocotb: the Verilated three-joint top called through ctypes.

The top is built as a shared library by :mod:`tb.bulk.verilated`. On the three joints'
time-multiplexed core (``fuzzypi3``, three channels, :class:`ChannelDriver`) each plant sample
is three valid cycles (joints 0, 1, 2) followed by ``latency - 1`` idle ones, and every cycle is
checked (``out_valid`` on exactly the three result cycles, ``out_ch``, ``r`` held between
results, ``in_ready``).

Two phases, both exact:

1. **Replay.** The golden closed loop runs on its own (``golden.closed_loop.ClosedLoop.run``,
   its controllers driving its arm) and records θ(n) and r(n). The RTL receives the sensor
   values of that run, sample by sample (ysp(n) from ``golden.setpoints``, y(n) =
   ``golden.quantise.to_fixed`` of θ(n) in degrees, the sensor's rounding), and its torques are
   compared with the golden r(n). While they are equal, the arm the RTL would drive is the
   golden arm (same torques, same deterministic plant), so up to the first mismatch this *is*
   the RTL in the loop, at the simulator's speed.
2. **Closed loop after a mismatch.** From the first differing sample k on, the RTL really
   drives the arm: a fresh ``ClosedLoop`` is advanced to k, the RTL is replayed to k, and then,
   one sample at a time, the loop's sensor feeds the RTL (``ClosedLoop.sensor``), the golden
   controllers compute their torques on the same values in lockstep (``control``), and the
   RTL's torques are applied (``apply``). Every torque and every angle is compared with the
   golden run from there to the end, so every mismatch is counted.

With zero mismatches phase 2 never runs: 10 s at N = 16 are one golden run (shared by every
architecture) and one library call per architecture.
"""

from __future__ import annotations

import time

import numpy as np

from golden.closed_loop import ClosedLoop
from golden.metrics import segment_metrics
from golden.quantise import to_fixed
from golden.setpoints import setpoint_deg
from tb.bulk.verilated import build_library, ports_of

__all__ = ["JOINTS", "MAX_REPORTS", "GoldenRun", "golden_run", "ChannelDriver",
           "driver", "run_direct"]

JOINTS = 3
#: Mismatches described in full (all are counted).
MAX_REPORTS = 10


class GoldenRun:
    """The golden loop's own run of ``samples`` samples and the sensor values it read."""

    def __init__(self, *, n: int, t: int, samples: int):
        t0, c0 = time.perf_counter(), time.process_time()
        loop = ClosedLoop(resolutions=(n,), t=t)
        traj = loop.run(samples)
        self.n, self.t, self.samples = n, t, samples
        self.plans = loop.plans[0]
        self.ts = loop.ts
        self.theta_deg = traj.theta_deg[:, 0, :]
        self.r = np.ascontiguousarray(traj.r_raw[:, 0, :])
        fmt = self.plans[0].ipm.y
        idx = np.arange(samples)
        self.ysp = to_fixed(setpoint_deg(idx, ts=self.ts), fmt).astype(np.int64)
        self.y = to_fixed(self.theta_deg, fmt).astype(np.int64)
        self.seconds = time.perf_counter() - t0
        self.cpu_seconds = time.process_time() - c0

    def inputs(self, start: int = 0, stop: int | None = None) -> dict:
        sl = slice(start, stop)
        out = {f"ysp{j}": np.ascontiguousarray(self.ysp[sl, j]) for j in range(JOINTS)}
        out.update({f"y{j}": np.ascontiguousarray(self.y[sl, j]) for j in range(JOINTS)})
        return out


_CACHE = {}


def golden_run(*, n: int, t: int, samples: int) -> GoldenRun:
    """The golden run of (n, t, samples), computed once per process."""
    key = (n, t, samples)
    if key not in _CACHE:
        _CACHE[key] = GoldenRun(n=n, t=t, samples=samples)
    return _CACHE[key]


def _perturb(r, joint, vmax):
    r = list(r)
    r[joint] += 1 if r[joint] < vmax else -1
    return r


class ChannelDriver:
    """The three joints on one time-multiplexed core (``fuzzypi3 --channels 3``): per plant
    sample, joints 0, 1, 2 on three consecutive valid cycles (``in_ch`` = the joint), their
    torques ``latency`` edges after each, so one plant sample takes ``latency + 2`` clocks.

    :meth:`samples` checks the cycle contract of every sample on the way: ``out_valid`` on
    exactly the three cycles of its results, ``out_ch`` = the joint there, ``r`` unchanged on
    every other cycle, ``in_ready`` = 1 throughout.
    """

    def __init__(self, lib, *, latency: int):
        self._lib = lib
        self.latency = latency
        self.clocks_per_sample = latency + JOINTS - 1
        self.held = 0

    def start(self):
        """Reset, then the C cycles in which the core clears its state memories."""
        lib = self._lib
        lib.reset()
        lib.run(np.ones(2, np.uint8), np.zeros(2, np.uint8),
                {p.name: np.zeros(2, np.int64) for p in lib.inputs})
        out = lib.run(np.zeros(JOINTS, np.uint8), np.zeros(JOINTS, np.uint8),
                      {p.name: np.zeros(JOINTS, np.int64) for p in lib.inputs})
        if not (out["in_ready"][-1] == 1 and not out["in_ready"][:-1].any()):
            raise AssertionError(f"in_ready after the reset is {out['in_ready'].tolist()}, not "
                                 f"0 for the {JOINTS} clearing cycles and 1 then")
        self.held = int(out["r"][-1])

    def samples(self, ysp, y) -> tuple:
        """Torques of the plant samples ``ysp``, ``y`` (shape (S, 3)), in order:
        ``(r (S, 3), contract violations, first violating sample or -1)``."""
        ysp, y = np.asarray(ysp, np.int64), np.asarray(y, np.int64)
        count = ysp.shape[0]
        period, lat = self.clocks_per_sample, self.latency
        cycles = count * period
        at = (np.arange(count) * period)[:, None] + np.arange(JOINTS)     # (S, 3) valid cycles
        valid = np.zeros(cycles, np.uint8)
        valid[at] = 1
        ins = {p.name: np.zeros(cycles, np.int64) for p in self._lib.inputs}
        ins["in_ch"][at] = np.arange(JOINTS)
        ins["ysp"][at], ins["y"][at] = ysp, y
        out = self._lib.run(np.zeros(cycles, np.uint8), valid, ins)
        res = at + lat - 1                        # the cycles of the results
        want_valid = np.zeros(cycles, bool)
        want_valid[res] = True
        r = out["r"]
        prev = np.concatenate(([self.held], r[:-1]))
        bad_cycle = ((out["out_valid"] != 0) != want_valid) | (out["in_ready"] != 1)
        bad_cycle |= ~want_valid & (r != prev)
        bad = np.zeros(count, bool)
        np.logical_or.at(bad, np.arange(cycles) // period, bad_cycle)
        bad |= np.any(out["out_ch"][res] != np.arange(JOINTS), axis=1)
        if cycles:
            self.held = int(r[-1])
        first = int(np.flatnonzero(bad)[0]) if bad.any() else -1
        return np.ascontiguousarray(r[res]), int(np.count_nonzero(bad)), first


def driver(lib, meta):
    """The :class:`ChannelDriver` of the top described by ``meta`` (three channels)."""
    if int(meta.get("channels", 1)) != JOINTS:
        raise ValueError(f"the loop drives a {JOINTS}-channel top, not one of "
                         f"{meta.get('channels', 1)} channel(s)")
    return ChannelDriver(lib, latency=int(meta["latency"]))


def run_direct(*, gen, settings, log=print) -> tuple:
    """Run the loop of one generated ``fuzzypi3`` top (``gen``); returns
    (record, build_s).

    ``settings`` is a :class:`tb.loop.settings.LoopSettings` (samples, optional mutant). The
    record has the keys of :mod:`tb.loop.cocotb_loop`'s, so :mod:`tb.loop.report` reads both.
    """
    from tb.loop.cocotb_loop import STREAM, check_same_controllers

    meta = gen.meta
    n, t = int(meta["parameters"]["n"]), int(meta["parameters"]["t"])
    latency = int(meta["latency"])
    samples = settings.samples
    inputs, outputs = ports_of(meta)
    lib = build_library(gen.verilog, top=gen.name, inputs=inputs, outputs=outputs, log=log)
    ref = golden_run(n=n, t=t, samples=samples)
    check_same_controllers(meta, ref.plans)
    limits = [(p.im.vmin_q, p.im.vmax_q) for p in ref.plans]
    drv = driver(lib, meta)
    cps = drv.clocks_per_sample
    t0, c0 = time.perf_counter(), time.process_time()
    drv.start()
    r_rtl, violations, first_violation = drv.samples(ref.ysp, ref.y)
    if settings.mutate:
        k, j = settings.mutate_at, settings.mutate_joint
        r_rtl[k] = _perturb(r_rtl[k], j, limits[j][1])
    bad = np.flatnonzero(np.any(r_rtl != ref.r, axis=1))
    reports = []
    counts = {"torque": 0, "reference_torque": 0, "trajectory": 0}
    theta = ref.theta_deg
    failed_apply = None
    phase2 = 0
    if violations:
        reports.append(f"cycle contract broken on {violations} samples, the first at sample "
                       f"{first_violation} (out_valid not exactly {latency} edges after the "
                       "sample, r changed before it, or out_ch/in_ready wrong)")
    if bad.size:
        k0 = int(bad[0])
        log(f"{gen.name}: torques differ from sample {k0} on; the RTL now drives the arm "
            "sample by sample")
        theta = theta.copy()
        r_rtl = r_rtl.copy()
        loop = ClosedLoop(resolutions=(n,), t=t)
        loop.run(k0, record=False)
        drv.start()
        if k0:
            drv.samples(ref.ysp[:k0], ref.y[:k0])
        for k in range(k0, samples):
            theta[k] = loop.theta_deg[0]
            ((ysp, y),) = loop.sensor()
            out, v, _ = drv.samples([ysp], [y])
            violations += v
            r = [int(x) for x in out[0]]
            if settings.mutate and k == settings.mutate_at:
                r = _perturb(r, settings.mutate_joint, limits[settings.mutate_joint][1])
            (gold,) = loop.control(((ysp, y),))
            r_rtl[k] = r
            phase2 += 1
            if tuple(r) != tuple(gold):
                counts["torque"] += 1
                if len(reports) < MAX_REPORTS:
                    reports.append(f"sample {k} (t = {k * ref.ts:.5f} s): ysp {ysp}, y {y}: "
                                   f"RTL r {tuple(r)}, golden loop r {tuple(gold)}")
            try:
                loop.apply((tuple(r),))
            except ValueError as exc:
                failed_apply = f"sample {k}: the arm refuses the RTL torques {r}: {exc}"
                theta = theta[:k + 1]
                r_rtl = r_rtl[:k + 1]
                break
        done = theta.shape[0]
        ref_r, ref_theta = ref.r[:done], ref.theta_deg[:done]
        counts["reference_torque"] = int(np.count_nonzero(np.any(r_rtl != ref_r, axis=1)))
        tbad = np.flatnonzero(np.any(theta != ref_theta, axis=1))
        counts["trajectory"] = int(tbad.size)
        for b in tbad[:max(0, MAX_REPORTS - len(reports))].tolist():
            reports.append(f"sample {b}: RTL-driven arm θ {theta[b].tolist()} deg, golden run "
                           f"θ {ref_theta[b].tolist()} deg")
        sample_bad = np.any(r_rtl != ref_r, axis=1) | np.any(theta != ref_theta, axis=1)
    else:
        done = samples
        sample_bad = np.zeros(samples, dtype=bool)
    # the golden run is counted in full, as if this architecture had run alone
    seconds = time.perf_counter() - t0 + ref.seconds
    cpu = time.process_time() - c0 + ref.cpu_seconds
    mismatched = int(np.count_nonzero(sample_bad)) + (1 if violations else 0)
    metrics = segment_metrics(theta[:done])
    saturated = [int(np.count_nonzero((r_rtl[:done, j] == lo) | (r_rtl[:done, j] == hi)))
                 for j, (lo, hi) in enumerate(limits)]
    record = {
        "stream": STREAM, "design": gen.name, "arch": meta["parameters"]["arch"], "n": n,
        "t": t, "latency": latency, "clocks_per_sample": cps,
        "cycles": done * cps, "channels": int(meta.get("channels", 1)), "samples": samples, "valid_in": done,
        "expected_valid_out": samples, "checked_valid": done, "compared": done * JOINTS,
        "torque_mismatches": counts["torque"],
        "reference_torque_mismatches": counts["reference_torque"],
        "trajectory_mismatches": counts["trajectory"], "mismatches": mismatched,
        "contract_violations": violations, "closed_loop_samples": phase2,
        "apply_error": failed_apply, "reports": reports,
        "seconds": round(seconds, 3),
        "samples_per_second": done / seconds if seconds else 0.0,
        "golden_run_seconds": round(ref.seconds, 3), "cpu_seconds": round(cpu, 3),
        "golden_run_cpu_seconds": round(ref.cpu_seconds, 3),
        "plant_seconds": done * ref.ts, "saturated_samples": saturated,
        "distinct_torques": [int(len(np.unique(r_rtl[:done, j]))) for j in range(JOINTS)],
        "final_theta_deg": theta[done - 1].tolist() if done else None,
        "mutant": ({"joint": settings.mutate_joint, "sample": settings.mutate_at}
                   if settings.mutate else None),
        "check": True, "engine": "direct",
    } | metrics
    return record, lib.build_seconds
