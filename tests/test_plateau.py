"""The plateau rule: a curve still falling by 5% over its last quarter of samples has not plateaued."""

import numpy as np
import pytest

from research.train.plateau import plateau


def test_a_falling_curve_has_not_plateaued_and_a_flat_one_has():
    samples = np.arange(1, 41) * 5000.0  # 40 epochs of 5000 samples
    falling = 2.0 * (samples / samples[0]) ** -0.3  # a power law: ~8% lower over the last quarter
    reading = plateau(samples, falling)
    assert not reading.plateaued and 0.07 < reading.drop < 0.10
    flat = 1.0 + 0.2 * np.exp(-samples / 20_000.0)  # decayed long before the last quarter
    assert plateau(samples, flat).plateaued


def test_the_start_of_the_last_quarter_is_interpolated():
    reading = plateau(np.array([0.0, 100.0]) + 100, np.array([2.0, 1.0]))  # S = 200, 0.75 S = 150: halfway
    assert reading.start_error_mm == pytest.approx(1.5) and reading.drop == pytest.approx(1 / 3)


def test_a_curve_it_cannot_read_is_refused():
    with pytest.raises(ValueError, match="increasing samples"):
        plateau(np.array([1.0, 1.0]), np.array([1.0, 0.9]))
    with pytest.raises(ValueError, match="finite"):
        plateau(np.array([1.0, 2.0]), np.array([1.0, np.nan]))
