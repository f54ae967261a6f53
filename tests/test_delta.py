"""Send-on-delta coding of the observation (sb3_snn.delta.DeltaEncoder)."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_snn.delta import DeltaEncoder


def test_first_call_sends_everything_then_only_what_moved_past_the_threshold():
    encoder = DeltaEncoder(threshold=0.1)
    first = np.array([[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]], dtype=np.float32)
    assert np.array_equal(encoder(first), first) and encoder.sent == 6 and encoder.seen == 6
    moved = first + np.array([[0.05, 0.2, -0.09], [0.0, -0.3, 0.11]], dtype=np.float32)
    held = encoder(moved)
    # 0.2, -0.3 and 0.11 moved by more than 0.1 and are sent; 0.05, -0.09 and 0 are not
    assert np.allclose(held, [[0.0, 1.2, 2.0], [3.0, 3.7, 5.11]], atol=1e-6)
    assert encoder.sent == 9 and encoder.seen == 12 and encoder.sent_rate == pytest.approx(0.75)
    assert held.dtype == np.float32 and held.shape == first.shape


def test_the_network_sees_the_truth_within_the_threshold_always():
    rng = np.random.default_rng(0)
    encoder = DeltaEncoder(threshold=0.25)
    x = np.zeros((4, 10))
    for _ in range(200):
        x = x + rng.normal(0, 0.1, x.shape)
        assert np.max(np.abs(encoder(x) - x)) <= 0.25 + 1e-12
    assert 0 < encoder.sent_rate < 1


def test_threshold_zero_is_exact_and_sends_only_changes():
    encoder = DeltaEncoder(threshold=0.0)
    predict = encoder.wrap(lambda obs: obs * 2.0)
    constant_column = np.array([[1.0, 0.5], [2.0, 0.5], [3.0, 0.5]])
    for row in constant_column:
        assert np.array_equal(predict(row[None]), row[None] * 2.0)
    assert encoder.sent == 2 + 1 + 1        # the constant input is sent once
    encoder.reset()
    assert encoder.held is None and np.isnan(encoder.sent_rate)


@pytest.mark.parametrize("threshold", [-0.1, float("nan"), float("inf"), True, "0.1", None])
def test_bad_threshold_is_refused_by_name(threshold):
    with pytest.raises(ValueError, match="threshold must be a finite number >= 0"):
        DeltaEncoder(threshold)


def test_nonfinite_or_reshaped_observations_are_refused():
    encoder = DeltaEncoder(0.1)
    with pytest.raises(ValueError, match="obs must be finite"):
        encoder(np.array([[np.nan, 0.0]]))
    encoder(np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"obs must keep its shape \(2, 3\)"):
        encoder(np.zeros((3, 3)))
