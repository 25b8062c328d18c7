"""cocotb test: the generated three-joint Fuzzy-PI Verilog in the closed loop of docs/spec.md §6.

Per plant sample n (t = n·t_s, t_s = 1e-5 s), with ``loop`` a
:class:`golden.closed_loop.GoldenLoop` whose arm the RTL drives::

    θ(n)          = loop.theta_deg                      the arm's angles (degrees)
    ysp(n), y(n)  = loop.sensor()                       raw [sM.N], the golden loop's sensor
    r_rtl(n)      = RTL(ysp(n), y(n))                   one valid sample, `latency` clocks
    r_gold(n)     = loop.control(ysp(n), y(n))          the golden controllers, same inputs
    loop.apply(r_rtl(n))                                the RTL torques over the step n -> n+1

and, computed alongside in blocks, the golden loop's own run ``ClosedLoop.run`` (its
controllers drive its own arm) gives θ_ref(n) and r_ref(n). Checked on every sample, ``==`` on
integers and on float64 bit patterns:

- r_rtl(n) == r_gold(n) (three joints) — the torque sequence, bit for bit;
- r_rtl(n) == r_ref(n) and θ(n) == θ_ref(n) — the RTL-driven arm follows the golden loop's
  own trajectory exactly (same plant engine, same torques, so identical floats);
- the cycle contract of :class:`tb.loop.rtl_controller.RTLController` (out_valid exactly
  ``latency`` cycles after the sample, r held before it).

Before the run the generator's meta data must describe the same three controllers as the
golden loop (spec TOML and width plan of each joint). The counts, the wall time and the error
metrics of :func:`golden.closed_loop.segment_metrics` go to the summary file
(``TB_SUMMARY``) as one record with ``"stream": "closed_loop"`` (``mismatches``: samples on
which any check failed; ``*_mismatches``: the samples each check failed on). Configuration:
:class:`tb.config.BenchConfig` and :class:`tb.loop.settings.LoopSettings`.
"""

from __future__ import annotations

import json
import os
import time

import numpy as np

import cocotb

from golden.closed_loop import ClosedLoop, GoldenLoop
from golden.metrics import segment_metrics
from tb.config import BenchConfig
from tb.loop.rtl_controller import JOINTS, controller
from tb.loop.settings import LoopSettings

__all__ = ["STREAM", "BLOCK", "MAX_REPORTS", "check_same_controllers", "closed_loop"]

#: Name of the summary record.
STREAM = "closed_loop"
#: Samples of the golden loop's own run computed per block.
BLOCK = 10_000
#: Mismatches described in full (all are counted).
MAX_REPORTS = 10
#: Samples between two progress lines in the log.
_PROGRESS = 100_000


def check_same_controllers(meta: dict, plans) -> None:
    """Fail unless the generated top holds the golden loop's three controllers.

    The top's one system with the joints' ``[[fuzzypi.channels]]`` entries
    (``meta["spec_toml"]``) must give, channel by channel, the golden loop's system, kp..vmax
    and width plan (``golden.plan.GeneralControllerPlan``), and its table of limits
    (``meta["channel_limits"]``) must hold the golden loop's.
    """
    from golden.general.plan import make_channel_plans
    from golden.general.spec_toml import loads_system, pi_channels
    from golden.spec import PI_KEYS

    specs = meta.get("spec_toml")
    assert int(meta["channels"]) == JOINTS, f"a {meta['channels']}-channel top, not {JOINTS}"
    assert isinstance(specs, list) and len(specs) == 1, \
        f"meta must hold the one system of the channels, not {specs!r:.80}"
    system = loads_system(specs[0])
    ours = make_channel_plans(system, JOINTS)
    for j, (mine, plan, pi) in enumerate(zip(ours, plans, pi_channels(system.fuzzypi))):
        assert mine.system == plan.system, \
            f"joint {j}: the generated top's system differs from the golden loop's"
        assert pi == {k: plan.system.fuzzypi[k] for k in PI_KEYS}, \
            f"joint {j}: the generated top's kp..vmax {pi} differ from the golden loop's"
        golden = json.loads(json.dumps(plan.summary()))
        stated = json.loads(json.dumps(mine.summary()))
        assert stated == golden, (f"joint {j}: the generated top's plan {stated} "
                                  f"differs from the golden loop's {golden}")
    table = meta.get("channel_limits")
    want = {"vmin_q": [p.im.vmin_q for p in plans], "vmax_q": [p.im.vmax_q for p in plans]}
    assert table is not None and {k: table[k] for k in want} == want, \
        f"the top's table of limits {table} is not the golden loop's {want}"


def _perturb(r: tuple, joint: int, vmax: int) -> tuple:
    """One LSB more on ``joint`` (one less when it sits at vmax)."""
    out = list(r)
    out[joint] += 1 if out[joint] < vmax else -1
    return tuple(out)


def _record(summary, record: dict) -> None:
    if summary:
        with open(summary, "a") as fh:
            fh.write(json.dumps(record) + "\n")


@cocotb.test()
async def closed_loop(dut):
    """The RTL torques and the arm they drive equal the golden closed loop, every sample."""
    cfg = BenchConfig.from_env()
    settings = LoopSettings.from_env()
    log = dut._log
    rtl = controller(dut, cfg.meta)
    n_bits = int(cfg.meta["parameters"]["n"])
    t_bits = int(cfg.meta["parameters"]["t"])
    assert cfg.n in (None, n_bits) and cfg.t in (None, t_bits), \
        f"TB_N/TB_T ({cfg.n}, {cfg.t}) differ from the top's ({n_bits}, {t_bits})"
    loop = GoldenLoop(n=n_bits, t=t_bits)                 # the arm the RTL drives
    reference = ClosedLoop(resolutions=(n_bits,), t=t_bits)   # the golden loop's own run
    plans = loop.plans
    check_same_controllers(cfg.meta, plans)
    limits = [(p.im.vmin_q, p.im.vmax_q) for p in plans]
    samples = settings.samples
    ts = reference.ts
    log.info("%s: N=%d T=%d arch=%s latency=%d (%d clocks per plant sample), %d samples "
             "(%.3f s of plant time)%s", cfg.meta["name"], n_bits, t_bits,
             cfg.meta["parameters"]["arch"], rtl.latency, rtl.clocks_per_sample, samples,
             samples * ts, f", mutant: one LSB on r{settings.mutate_joint} at sample "
             f"{settings.mutate_at}" if settings.mutate else "")

    await rtl.start()
    theta = np.empty((samples, JOINTS))
    r_all = np.empty((samples, JOINTS), dtype=np.int64)
    bad_sample = np.zeros(samples, dtype=bool)      # any check failed on this sample
    reports = []
    counts = {"torque": 0, "reference_torque": 0, "trajectory": 0}
    failed_apply = None
    compared = 0
    t0 = time.perf_counter()
    start = 0
    while start < samples and failed_apply is None:
        block = min(BLOCK, samples - start)
        ref = reference.run(block)
        ref_theta = ref.theta_deg[:, 0, :]
        ref_r = [tuple(row) for row in ref.r_raw[:, 0, :].tolist()]
        for i in range(block):
            k = start + i
            theta[k] = loop.theta_deg
            ysp, y = loop.sensor()
            r = await rtl.sample(ysp, y)
            if settings.mutate and k == settings.mutate_at:
                r = _perturb(r, settings.mutate_joint, limits[settings.mutate_joint][1])
                log.warning("mutant: sample %d, r%d read as %d, used as %d", k,
                            settings.mutate_joint, rtl.last[settings.mutate_joint],
                            r[settings.mutate_joint])
            gold = loop.control(ysp, y)
            r_all[k] = r
            compared += 1
            if r != gold:
                counts["torque"] += 1
                bad_sample[k] = True
                if len(reports) < MAX_REPORTS:
                    reports.append(f"sample {k} (t = {k * ts:.5f} s): ysp {ysp}, y {y}: "
                                   f"RTL r {r}, golden loop r {gold}")
            if r != ref_r[i]:
                counts["reference_torque"] += 1
                bad_sample[k] = True
                if len(reports) < MAX_REPORTS:
                    reports.append(f"sample {k}: RTL r {r}, golden run r {ref_r[i]}")
            try:
                loop.apply(r)
            except ValueError as exc:
                failed_apply = f"sample {k}: the arm refuses the RTL torques {r}: {exc}"
                break
            if (k + 1) % _PROGRESS == 0:
                log.info("%d samples, %.1f s, %d torque mismatches", k + 1,
                         time.perf_counter() - t0, counts["torque"])
        done = start + i + 1
        bad = np.flatnonzero(np.any(theta[start:done] != ref_theta[:done - start], axis=1))
        counts["trajectory"] += len(bad)
        bad_sample[start + bad] = True
        for b in bad[:max(0, MAX_REPORTS - len(reports))]:
            k = start + int(b)
            reports.append(f"sample {k}: RTL-driven arm θ {theta[k].tolist()} deg, golden run "
                           f"θ {ref_theta[b].tolist()} deg")
        start += block
    seconds = time.perf_counter() - t0
    done = compared
    metrics = segment_metrics(theta[:done])
    saturated = [int(np.count_nonzero((r_all[:done, j] == lo) | (r_all[:done, j] == hi)))
                 for j, (lo, hi) in enumerate(limits)]
    mismatched = int(np.count_nonzero(bad_sample))
    record = {
        "stream": STREAM, "design": cfg.meta["name"], "arch": cfg.meta["parameters"]["arch"],
        "n": n_bits, "t": t_bits, "latency": rtl.latency,
        "clocks_per_sample": rtl.clocks_per_sample, "cycles": rtl.cycles,
        "samples": samples, "valid_in": done, "expected_valid_out": samples,
        "checked_valid": done, "compared": done * JOINTS,
        "torque_mismatches": counts["torque"],
        "reference_torque_mismatches": counts["reference_torque"],
        "trajectory_mismatches": counts["trajectory"], "mismatches": mismatched,
        "apply_error": failed_apply, "reports": reports,
        "seconds": round(seconds, 3), "samples_per_second": done / seconds if seconds else 0.0,
        "plant_seconds": done * ts, "saturated_samples": saturated,
        "distinct_torques": [int(len(np.unique(r_all[:done, j]))) for j in range(JOINTS)],
        "final_theta_deg": theta[done - 1].tolist() if done else None,
        "mutant": ({"joint": settings.mutate_joint, "sample": settings.mutate_at}
                   if settings.mutate else None),
        "check": True,
    } | metrics
    _record(os.environ.get("TB_SUMMARY"), record)
    log.info("%d samples compared in %.1f s (%.0f samples/s): %d torque mismatches against "
             "the golden loop, %d against its own run, %d trajectory samples differ",
             done, seconds, record["samples_per_second"], counts["torque"],
             counts["reference_torque"], counts["trajectory"])
    assert failed_apply is None, failed_apply
    assert mismatched == 0, (f"{mismatched} of {done} samples differ: {counts['torque']} "
                             f"torque, {counts['reference_torque']} golden-run torque and "
                             f"{counts['trajectory']} trajectory mismatches; first ones:\n"
                             + "\n".join(reports))
    assert done == samples, f"{done} of {samples} samples compared"

