"""A fixed output scale (``Output(center=, scale=)``, docs/numerics.md §1): the port keeps that
scale and the values the consequents produce beyond it saturate, as a v1 file means."""

import numpy as np
import pytest

from golden.general.model import evaluate
from golden.general.plan import make_general_plan
from golden.general.scaling import output_scales
from golden.general.spec_toml import load_system, to_toml
from golden.general.system import MF, FuzzySystem, Input, Output, Rule
from golden.general.random_system import random_grid_system


def _system(scale):
    # one input on [-1, 1], two ramps; the rules' constants 1.5 and -1.5 reach beyond [-1, 1)
    x = Input(name="x", lo=-1.0, hi=1.0, mfs=(MF(name="neg", kind="rt", params=(-0.5, 0.5)),
                                              MF(name="pos", kind="lt", params=(-0.5, 0.5))))
    out = Output(name="y", lo=-1.0, hi=1.0, center=None if scale is None else 0.0, scale=scale)
    rules = (Rule(antecedents=(0,), consequents=((0.0, -1.5),)),
             Rule(antecedents=(1,), consequents=((0.0, 1.5),)))
    return FuzzySystem(n=8, t=4, inputs=(x,), outputs=(out,), rules=rules)


@pytest.mark.parametrize("divider", ["fixed", "binary32"])
def test_fixed_scale_saturates_where_the_rule_would_widen(divider):
    assert output_scales(_system(None))[0].scale == 2.0          # the rule widens s
    assert output_scales(_system(1.0))[0].scale == 1.0
    raw = np.arange(-256, 256)[:, None]
    vd = evaluate(make_general_plan(_system(1.0)), raw, divider=divider)["vd"][:, 0]
    # x <= -0.5: only "neg" fires, y = -1.5 -> -256; x >= 0.5: y = 1.5 -> 255 (saturated)
    assert np.all(vd[raw[:, 0] <= -128] == -256) and np.all(vd[raw[:, 0] >= 128] == 255)
    # in between y = 1.5·x/0.5·... crosses 0 monotonically: the unsaturated part is a ramp
    mid = vd[(raw[:, 0] > -128) & (raw[:, 0] < 128)]
    assert np.all(np.diff(mid) >= 0) and mid[0] == -256 and mid[-1] == 255
    assert abs(int(vd[raw[:, 0] == 0][0])) <= 1


def test_fixed_scale_round_trips_and_is_checked(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(to_toml(_system(1.0)))
    assert "scale = 1" in path.read_text()
    back = load_system(path)
    assert back.outputs[0].scale == 1.0 and back.outputs[0].center == 0.0
    bad = Output(name="y", lo=-1.0, hi=1.0, center=0.0, scale=0.5)      # [-0.5, 0.5] too small
    with pytest.raises(ValueError, match="must cover its range"):
        output_scales(FuzzySystem(n=8, t=4, inputs=_system(1.0).inputs, outputs=(bad,),
                                  rules=_system(1.0).rules))


def test_v1_files_keep_the_unit_output_scale():
    # random v1 specs: coefficients in (-1, 1) make A·x0 + B·x1 + C reach up to 3
    widened = 0
    for seed in range(1000, 1012):
        system = random_grid_system(seed)
        assert output_scales(system)[0].scale == 1.0
        free = FuzzySystem(n=system.n, t=system.t, inputs=system.inputs,
                           outputs=(Output(name="vd", lo=-1.0, hi=1.0),), rules=system.rules)
        widened += output_scales(free)[0].scale > 1.0
    assert widened > 0          # without the fixed scale these would change meaning


@pytest.mark.parametrize("divider", ["fixed", "binary32"])
def test_hardware_saturates_as_the_model(divider):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from test_hdl_general import _check

    from hdl_gen.general import GeneralTSFIM

    plan = make_general_plan(_system(1.0))
    raw = np.arange(-256, 256, 3)[:, None]
    vd = _check(plan, GeneralTSFIM(plan=plan, arch="pipeline", divider=divider), raw=raw)
    assert vd.min() == -256 and vd.max() == 255
