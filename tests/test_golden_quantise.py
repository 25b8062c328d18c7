"""Round half up and saturation primitives (docs/numerics.md §Operators), hand-computed values."""

import numpy as np
import pytest

from golden.formats import Q
from golden.quantise import check_raw, requantise, rhu, sat, to_fixed


@pytest.mark.parametrize("v, s, expected", [
    (-3, 1, -1),     # -1.5 -> -1 (half up is towards +inf)
    (-5, 1, -2),     # -2.5 -> -2
    (5, 1, 3),       # 2.5 -> 3
    (3, 1, 2),       # 1.5 -> 2
    (-1, 1, 0),      # -0.5 -> 0
    (1, 1, 1),       # 0.5 -> 1
    (7, 2, 2),       # 1.75 -> 2
    (-7, 2, -2),     # -1.75 -> -2
    (6, 2, 2),       # 1.5 -> 2
    (-6, 2, -1),     # -1.5 -> -1
    (5, 2, 1),       # 1.25 -> 1
    (-5, 2, -1),     # -1.25 -> -1
    (123, 0, 123),   # s = 0 is the identity
    (-123, 0, -123),
    (2**40 + 2**19, 20, 2**20 + 1),   # exact half at a large magnitude
    (-(2**40) - 2**19, 20, -(2**20)),
])
def test_rhu_hand_values(v, s, expected):
    assert rhu(v, s) == expected
    assert rhu(np.array([v], dtype=np.int64), s).tolist() == [expected]


def test_rhu_rejects_bad_shift_and_values():
    with pytest.raises(ValueError, match="shift s"):
        rhu(3, -1)
    with pytest.raises(TypeError, match="shift s"):
        rhu(3, 1.0)
    with pytest.raises(TypeError, match="integer"):
        rhu(np.array([1.5]), 1)
    with pytest.raises(TypeError, match="integer"):
        rhu(1.5, 1)


def test_sat():
    assert sat(5, -4, 3) == 3
    assert sat(-5, -4, 3) == -4
    assert sat(2, -4, 3) == 2
    assert sat(np.array([-9, -4, 0, 3, 9]), -4, 3).tolist() == [-4, -4, 0, 3, 3]
    with pytest.raises(ValueError, match="lo <= hi"):
        sat(0, 1, 0)


def test_requantise_rounds_then_saturates():
    fmt = Q(1, 3, True)                  # [s4.3]: -8..7
    # 7.5 LSB (= 15 >> 1) rounds to 8, then saturates to 7; -8.5 rounds to -8 (no saturation)
    assert requantise(np.array([15, -17, 14, -18]), 1, fmt).tolist() == [7, -8, 7, -8]
    with pytest.raises(TypeError, match="Q"):
        requantise(1, 1, "s4.3")


def test_to_fixed_half_up_and_saturation():
    fmt = Q(1, 8, True)                  # [s9.8], N = 8
    lsb = 2.0 ** -8
    values = [0.0, 0.5 * lsb, -0.5 * lsb, 1.5 * lsb, -1.5 * lsb, -2.5 * lsb, 0.49 * lsb,
              1.0, 1.0 - lsb, 1.0 - 0.5 * lsb, -1.0, -1.0 - 0.5 * lsb, -7.0, 7.0, 0.25]
    expected = [0, 1, 0, 2, -1, -2, 0,
                255, 255, 255, -256, -256, -256, 255, 64]
    assert to_fixed(values, fmt).tolist() == expected
    assert to_fixed(np.array([[0.5 * lsb]]), fmt).shape == (1, 1)


def test_to_fixed_grid_point():
    # linspace(-1, 1, 100)[1] = -1 + 2/99 = -0.979797..., times 256 = -250.828... -> -251
    x = np.linspace(-1.0, 1.0, 100)
    k = to_fixed(x, Q(1, 8, True))
    assert k[0] == -256 and k[-1] == 255 and k[1] == -251
    # 1/99 * 256 = 2.5858 -> 3 (index 50: 1/99)
    assert k[50] == 3


def test_to_fixed_rejects_bad_input():
    with pytest.raises(ValueError, match="finite"):
        to_fixed([np.nan], Q(1, 8, True))
    with pytest.raises(TypeError, match="Q"):
        to_fixed([0.0], 8)


def test_check_raw_names_the_parameter():
    fmt = Q(1, 8, True)
    with pytest.raises(ValueError, match=r"x0 must be in \[-256, 255\]"):
        check_raw("x0", [256], fmt)
    with pytest.raises(TypeError, match="x1 must be raw integers"):
        check_raw("x1", [0.5], fmt)
    assert check_raw("x0", [-256, 255], fmt).dtype == np.int64
