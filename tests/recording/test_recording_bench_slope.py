"""The memory bench's flat test (scripts/bench_parts/recording.py): a repeating per-segment sawtooth is
not growth, a real trend is seen at its true size, a cut-off last segment is left out."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

_PATH = Path(__file__).resolve().parents[2] / "scripts" / "bench_parts" / "recording.py"
_spec = importlib.util.spec_from_file_location("bench_recording_under_test", _PATH)
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)  # type: ignore[union-attr]

STEP_MIN = 5 / 60  # a sample every 5 s of input, as the bench takes them


def _samples(minutes: float, trend_mb_per_min: float, rise_mb: float = 16.0, segment_min: float = 2.0):
    """(minute, segment, RSS) every 5 s: a linear rise of ``rise_mb`` through each segment, back
    at every switch, plus a steady trend (sample counts in integers: no float phase drift)."""
    per_seg = round(segment_min / STEP_MIN)
    k = np.arange(round(minutes / STEP_MIN))
    t = k * STEP_MIN
    rss = 40.0 + rise_mb * (k % per_seg) / per_seg + trend_mb_per_min * t
    return [(float(a), int(b) + 1, float(c)) for a, b, c in zip(t, k // per_seg, rss)]


def test_a_repeating_sawtooth_is_not_growth():
    got = bench.steady_state_slope(_samples(10.0, 0.0), 2.0)
    assert got["slope"] == pytest.approx(0.0, abs=1e-6)
    # the raw-sample line is tilted by A / (k^2 P) = 16 / (4^2 * 2) = 0.5 MB/min
    assert got["all_samples_slope"] == pytest.approx(0.5, abs=0.03)
    assert got["whole_segments_fitted"] == 4


@pytest.mark.parametrize("trend", [0.3, 0.6, 2.0])
def test_a_real_trend_shows_at_its_size(trend):
    got = bench.steady_state_slope(_samples(10.0, trend), 2.0)
    assert got["slope"] == pytest.approx(trend, abs=1e-6)
    assert (got["slope"] <= bench.FLAT_MB_PER_MIN) == (trend <= bench.FLAT_MB_PER_MIN)


def test_a_cut_off_last_segment_is_not_fitted_and_few_segments_give_no_slope():
    got = bench.steady_state_slope(_samples(9.0, 0.0), 2.0)  # segment 5 holds only 1 min
    assert got["whole_segments_fitted"] == 3 and got["slope"] == pytest.approx(0.0, abs=1e-6)
    assert bench.steady_state_slope(_samples(5.0, 1.0), 2.0)["slope"] is None  # 1.5 whole later segments
