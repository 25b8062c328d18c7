"""The architecture variants and the latency rule, declared once.

Every pipelined block of the generator is a datapath with named register cut points in a fixed
order (:mod:`hdl_gen.pipeline`); a variant is a choice of enabled cuts. This module holds

- :data:`ARCHS`, the paper's two variants, and their presets of cuts for the TS-FIMM
  (:data:`TSFIMM_PRESETS`) and for the TS-FIMM inside a Fuzzy-PI (:data:`FUZZYPI_PRESETS`, where
  the IM's output register is the one register of the one-shot variant);
- :func:`latency`, the one latency rule: each enabled cut is one register on every path, so a
  block's latency is the number of its enabled cuts.

The TS-FIMM, the OFM, the quotient, the Fuzzy-PI tops, the generator and the testbench matrix
read these; none repeats them.
"""

from __future__ import annotations

__all__ = ["ARCHS", "TSFIMM_PRESETS", "FUZZYPI_PRESETS", "latency", "preset_name",
           "StagedPipeline"]

#: The two variants of the paper (docs/spec.md §5), one-shot first.
ARCHS = ("oneshot", "pipeline")

#: Register cuts of the TS-FIMM for each variant: TS-FIMM-OS registers its output; TS-FIMM-P
#: has the paper's registers between input, MFM, OM, OFM and output.
TSFIMM_PRESETS = {"oneshot": ("out",), "pipeline": ("in", "mfm", "om", "out")}

#: Register cuts of the TS-FIMM inside a Fuzzy-PI: none one-shot (the IM's R register is the
#: only pipeline register), the TS-FIMM-P cuts pipelined.
FUZZYPI_PRESETS = {"oneshot": (), "pipeline": TSFIMM_PRESETS["pipeline"]}


def latency(stages) -> int:
    """Clock cycles through a block with the enabled cuts ``stages``: one per cut."""
    return len(tuple(stages))


def preset_name(stages, presets=TSFIMM_PRESETS) -> str | None:
    """The variant whose preset is ``stages``, or None."""
    for name, cuts in presets.items():
        if tuple(stages) == cuts:
            return name
    return None


class StagedPipeline:
    """The pipeline properties of a component whose cuts are ``self._cuts`` (every cut point,
    in order), ``self._stages`` (the enabled ones) and ``self._presets`` (its variants)."""

    _presets = TSFIMM_PRESETS

    @property
    def arch(self) -> str:
        """``"oneshot"``, ``"pipeline"``, or ``"custom"`` when ``stages`` is neither."""
        return preset_name(self._stages, self._presets) or "custom"

    @property
    def cuts(self) -> tuple:
        """Every cut point of the component, in pipeline order."""
        return self._cuts

    @property
    def stages(self) -> tuple:
        """Register cut points, in pipeline order."""
        return self._stages

    @property
    def latency(self) -> int:
        """Clock cycles from a sample on the inputs to its results: one per enabled cut."""
        return latency(self._stages)

    @property
    def reset(self) -> str:
        """What ``rst`` resets: ``"all"`` registers or the ``"control"`` ones only
        (:data:`hdl_gen.pipeline.RESETS`)."""
        return self._reset
