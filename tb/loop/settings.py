"""What one RTL-in-the-loop run does, read from the ``TB_LOOP_*`` environment variables.

The launchers (:mod:`tb.loop.runner`) set these; the cocotb module reads them with
:meth:`LoopSettings.from_env` (the design, N, T and the meta data come from
:class:`tb.config.BenchConfig`):

=========================  ====================================================================
``TB_LOOP_SAMPLES``        plant samples (one RTL sample each), 1 .. 10^6 (10 s); default 20,000
``TB_LOOP_MUTATE``         ``1``: add one LSB to the RTL torque of one joint at one sample
                           (the check must then fail); default off
``TB_LOOP_MUTATE_JOINT``   joint of the mutant, 0..2 (port ``r<j>``); default 1
``TB_LOOP_MUTATE_AT``      sample of the mutant; default 1,000 (or the last sample if fewer)
=========================  ====================================================================

The mutant adds one LSB, or subtracts it when the torque sits at the joint's upper limit (so
the perturbed torque is still one the arm accepts).
"""

from __future__ import annotations

import dataclasses
import os

from golden.setpoints import total_samples

__all__ = ["DEFAULT_SAMPLES", "DEFAULT_MUTATE_AT", "LoopSettings"]

#: Samples of a run when ``TB_LOOP_SAMPLES`` is not set: 0.2 s of plant time.
DEFAULT_SAMPLES = 20_000
#: Sample of the mutant when ``TB_LOOP_MUTATE_AT`` is not set.
DEFAULT_MUTATE_AT = 1_000


def _env_int(name: str, default: int, lo: int, hi: int) -> int:
    raw = os.environ.get(name, "").strip()
    if not raw:
        return default
    try:
        value = int(raw, 0)
    except ValueError:
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], not {raw!r}") from None
    if not lo <= value <= hi:
        raise ValueError(f"{name} must be in [{lo}, {hi}], not {value}")
    return value


def _env_flag(name: str) -> bool:
    raw = os.environ.get(name, "").strip().lower()
    if raw in ("", "0", "no", "false", "off"):
        return False
    if raw in ("1", "yes", "true", "on"):
        return True
    raise ValueError(f"{name} must be 0 or 1, not {raw!r}")


@dataclasses.dataclass(frozen=True)
class LoopSettings:
    """Length of the run and the optional one-LSB mutant.

    Attributes
    ----------
    samples : int
        Plant samples, 1 .. :func:`golden.setpoints.total_samples`.
    mutate : bool
        Perturb the RTL torque of ``mutate_joint`` at sample ``mutate_at`` by one LSB.
    mutate_joint : int
        0..2.
    mutate_at : int
        0 .. samples - 1 (checked against ``samples`` only when ``mutate`` is set).
    """

    samples: int = DEFAULT_SAMPLES
    mutate: bool = False
    mutate_joint: int = 1
    mutate_at: int = DEFAULT_MUTATE_AT

    def __post_init__(self):
        total = total_samples()
        for name, value, lo, hi in (("samples", self.samples, 1, total),
                                    ("mutate_joint", self.mutate_joint, 0, 2),
                                    ("mutate_at", self.mutate_at, 0,
                                     self.samples - 1 if self.mutate else total - 1)):
            if isinstance(value, bool) or not isinstance(value, int):
                raise TypeError(f"{name} must be an integer in [{lo}, {hi}], not {value!r}")
            if not lo <= value <= hi:
                raise ValueError(f"{name} must be in [{lo}, {hi}], not {value}")
        if not isinstance(self.mutate, bool):
            raise TypeError(f"mutate must be a bool, not {self.mutate!r}")

    @classmethod
    def from_env(cls, *, samples: int = DEFAULT_SAMPLES) -> "LoopSettings":
        """The settings of the ``TB_LOOP_*`` variables; ``samples`` when none is given."""
        total = total_samples()
        samples = _env_int("TB_LOOP_SAMPLES", samples, 1, total)
        mutate = _env_flag("TB_LOOP_MUTATE")
        last = samples - 1 if mutate else total - 1
        return cls(samples=samples, mutate=mutate,
                   mutate_joint=_env_int("TB_LOOP_MUTATE_JOINT", 1, 0, 2),
                   mutate_at=_env_int("TB_LOOP_MUTATE_AT", min(DEFAULT_MUTATE_AT, samples - 1),
                                      0, last))

    def env(self) -> dict:
        """The ``TB_LOOP_*`` variables that reproduce these settings."""
        return {"TB_LOOP_SAMPLES": self.samples, "TB_LOOP_MUTATE": int(self.mutate),
                "TB_LOOP_MUTATE_JOINT": self.mutate_joint, "TB_LOOP_MUTATE_AT": self.mutate_at}
