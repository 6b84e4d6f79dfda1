"""The fast paths of E_THF1 and E_PHF2 (complex pixel pairs, OpenCV's logarithm, the 8-bit nodes).

They are checked against PyWavelets (``method="reference"``) on float and 8-bit frames of
odd and even sizes, tiny and constant frames, views, and against the scores the previous
implementation gave (pinned below).
"""

from __future__ import annotations

import threading

import numpy as np
import pytest

from workbench.errors import ConfigError, InvalidImageError
from workbench.focus import e_phf2, e_thf1
from workbench.focus.wavelet import crop_to_levels, integer_haar_details, integer_packet_nodes
from workbench.focus.wavelet_entropy import haar_entropy, workspace
from workbench.focus.wavelet_transforms import unit_float_image

MEASURES = {"e_thf1": e_thf1, "e_phf2": e_phf2}
# Tiny, odd and even; one row block and many; wider than a block's pixels (8 x 70002).
SHAPES = [(2, 2), (3, 3), (4, 4), (5, 9), (8, 8), (33, 47), (64, 48), (4, 1002), (1001, 6), (301, 487)]
SHAPES += [(8, 70002)]


def _reference(name: str, frame: np.ndarray) -> float:
    return MEASURES[name](frame, method="reference")


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("name", ["e_thf1", "e_phf2"])
def test_fast_float_path_equals_pywavelets(name, shape):
    frame = np.random.default_rng([1, *shape]).random(shape)
    if name == "e_phf2" and min(shape) < 4:  # two levels need 4 px a side
        with pytest.raises(ConfigError, match="too small"):
            e_phf2(frame, method="fast")
        return
    assert MEASURES[name](frame, method="fast") == pytest.approx(_reference(name, frame), rel=1e-12)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("name", ["e_thf1", "e_phf2"])
def test_8_bit_path_equals_pywavelets_on_the_frame_over_255(name, shape):
    frame = np.random.default_rng([2, *shape]).integers(0, 256, shape, dtype=np.uint8)
    if name == "e_phf2" and min(shape) < 4:
        with pytest.raises(ConfigError, match="too small"):
            e_phf2(frame)
        return
    assert MEASURES[name](frame) == pytest.approx(_reference(name, frame / 255.0), rel=1e-12)


def test_8_bit_nodes_are_the_level_1_sums_taken_twice():
    frame = crop_to_levels(np.random.default_rng(3).integers(0, 256, (45, 58), dtype=np.uint8), 2)
    h1, v1, d1 = integer_haar_details(frame)
    twice = (integer_haar_details(h1)[0], integer_haar_details(v1)[1], integer_haar_details(d1)[2])
    nodes = integer_packet_nodes(frame)
    assert nodes.dtype == np.int16
    assert nodes.shape == (3, 11, 14)
    for node, same in zip(nodes, twice, strict=True):
        np.testing.assert_array_equal(node, same)


def test_8_bit_nodes_reach_the_largest_level_2_coefficient():
    block = np.array([255, 0, 0, 255], dtype=np.uint8)
    frame = (np.outer(block == 255, block == 255) | np.outer(block == 0, block == 0)).astype(np.uint8) * 255
    nodes = integer_packet_nodes(frame)
    assert np.abs(nodes).max() == 8 * 255  # dd of the + - - + pattern both ways
    assert nodes[2, 0, 0] == 8 * 255


@pytest.mark.parametrize("name", ["e_thf1", "e_phf2"])
@pytest.mark.parametrize("level", [0.0, 0.37, 1.0])
def test_constant_frames_score_zero_on_every_path(name, level):
    frame = np.full((20, 28), level)
    for method in ("fast", "reference"):
        assert MEASURES[name](frame, method=method) == 0.0
    assert MEASURES[name](np.full((20, 28), round(level * 255), dtype=np.uint8)) == 0.0


@pytest.mark.parametrize("name", ["e_thf1", "e_phf2"])
def test_views_and_other_float_layouts_give_the_contiguous_frames_score(name):
    base = np.random.default_rng(4).random((66, 90))
    expected = MEASURES[name](np.ascontiguousarray(base[:, 1:]), method="fast")
    for frame in (base[:, 1:], np.asfortranarray(base[:, 1:]), base[:, 1:][::-1][::-1]):
        assert MEASURES[name](frame, method="fast") == expected
    strided = base[::2, ::3]
    assert MEASURES[name](strided, method="fast") == MEASURES[name](strided.copy(), method="fast")
    single = base.astype(np.float32)
    assert MEASURES[name](single, method="fast") == pytest.approx(
        _reference(name, single.astype(np.float64)), rel=1e-12
    )


# Scores of the implementation these paths replaced (strided Haar sums, numpy's logarithm,
# float64 throughout), as its repr printed them. The fast paths change the order of a few
# sums and take OpenCV's logarithm (within an ulp of numpy's): measured at most 1.2e-15
# relative on these, on the 640 x 480 bench frame and on real brightfield and
# fluorescence frames; pinned at 1e-12.
PINNED = [
    ((64, 48), 1, 1, 347.2304111852584, 85.56249231139634),
    ((481, 641), 2, 1, 34706.94930731153, 8481.089331149033),
    ((37, 1203), 3, 2, 5000.791328573564, 1218.0866988085263),
]


@pytest.mark.parametrize(("shape", "seed", "power", "thf1", "phf2"), PINNED)
def test_scores_stay_those_of_the_previous_implementation(shape, seed, power, thf1, phf2):
    frame = np.random.default_rng(seed).random(shape) ** power
    assert e_thf1(frame) == pytest.approx(thf1, rel=1e-12)
    assert e_phf2(frame) == pytest.approx(phf2, rel=1e-12)
    assert abs(e_thf1(frame) - thf1) <= 4e-15 * thf1  # the size of the change, not just a bound


def test_unit_float_image_accepts_and_refuses_what_as_float_image_does():
    frame = np.array([[0.0, 0.5], [1.0, 5e-324]])
    assert unit_float_image(frame) is frame
    signed_zero = np.array([[-0.0, 1.0]])
    assert unit_float_image(signed_zero) is signed_zero  # -0.0 is in [0, 1]: the full check says so
    for bad in (1.0 + 2e-16, -1e-300, np.nan, np.inf, -np.inf):
        with pytest.raises(InvalidImageError):
            unit_float_image(np.array([[0.5, bad]]))
    assert unit_float_image(np.array([[0, 255]], dtype=np.uint8)).tolist() == [[0.0, 1.0]]


@pytest.mark.parametrize("name", ["e_thf1", "e_phf2"])
def test_out_of_range_float_frames_are_refused_by_the_fast_path(name):
    frame = np.random.default_rng(5).random((16, 16))
    frame[3, 4] = 1.5
    with pytest.raises(InvalidImageError, match=r"\[0, 1\]"):
        MEASURES[name](frame, method="fast")


def test_scratch_arrays_are_kept_per_thread():
    here = workspace("test", (3, 4))
    assert workspace("test", (3, 4)) is here
    assert workspace("test", (3, 5)) is not here
    other: list[np.ndarray] = []
    thread = threading.Thread(target=lambda: other.append(workspace("test", (3, 5))))
    thread.start()
    thread.join()
    assert other[0] is not workspace("test", (3, 5))


def test_threads_scoring_at_once_get_each_their_own_score():
    frames = [np.random.default_rng(k).random((96, 128)) for k in range(4)]
    expected = [(e_thf1(f), e_phf2(f)) for f in frames]
    got: dict[int, list[tuple[float, float]]] = {}

    def score(k: int) -> None:
        for _ in range(3):
            got[k] = [(e_thf1(f), e_phf2(f)) for f in frames]

    threads = [threading.Thread(target=score, args=(k,)) for k in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(got[k] == expected for k in range(3))


def test_the_fast_entropy_has_levels_1_and_2_only():
    with pytest.raises(ConfigError, match="level"):
        haar_entropy(np.zeros((8, 8)), level=3)
