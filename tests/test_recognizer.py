"""The eye: the recogniser's exactness, reproducibility, persistence, accuracy, bad input."""

import numpy as np
import pytest

from classifier.dataset import load_image, load_manifest
from classifier.evaluate import evaluate
from classifier.features import scan, score_maps
from classifier.recognizer import Recognizer, load_or_train, train


@pytest.fixture(scope="module")
def recognizer():
    return load_or_train("svm")


@pytest.fixture(scope="module")
def test_images():
    samples = load_manifest("test")
    return samples, [load_image(s) for s in samples]


def test_fast_score_maps_equal_the_window_features(recognizer, test_images):
    image = test_images[1][0]
    windows = scan(image, recognizer.channels)
    slow = windows.features @ recognizer.weights + recognizer.bias
    fast = np.concatenate([m.scores.ravel() for m in
                           score_maps(image, recognizer.channels, recognizer.weights,
                                      recognizer.bias)])
    assert fast.shape == slow.shape
    assert np.abs(fast - slow).max() < 1e-3


def test_training_is_reproducible_for_a_seed():
    subset = load_manifest("train")[::8]
    first, second = train("svm", seed=3, samples=subset), train("svm", seed=3, samples=subset)
    assert np.array_equal(first.weights, second.weights) and first.bias == second.bias
    other = train("svm", seed=4, samples=subset)
    assert not np.array_equal(first.weights, other.weights)


def test_saved_model_loads_and_answers_the_same(recognizer, test_images, tmp_path):
    recognizer.save(tmp_path / "model.npz")
    loaded = Recognizer.load(tmp_path / "model.npz")
    for image in test_images[1][:10]:
        assert loaded.detect(image) == recognizer.detect(image)


def test_known_target_image_is_recognised_and_empty_one_is_not(recognizer, test_images):
    samples, images = test_images
    target = next(i for i, s in enumerate(samples) if s.case == "mid")
    empty = next(i for i, s in enumerate(samples) if s.case == "empty")
    found = recognizer.detect(images[target])
    assert found.present, found
    assert abs(found.bearing_deg - samples[target].bearing_deg) < 3.0, \
        (found, samples[target].bearing_deg)
    assert not recognizer.detect(images[empty]).present


def test_held_out_accuracy_matches_the_report_and_the_goal(recognizer, test_images):
    samples, images = test_images
    report = evaluate(recognizer)
    right = sum(bool(s.label) == recognizer.detect(image).present
                for s, image in zip(samples, images, strict=True))
    assert report["accuracy"] == pytest.approx(right / len(samples))
    assert report["accuracy"] >= 0.95, report["by_case"]
    assert report["bearing_error_median_deg"] <= 3.0


@pytest.mark.parametrize("bad, message", [
    ([[1, 2, 3]], "must be a numpy array, not list"),
    (np.zeros((240, 320, 3), dtype=np.float32), "must be uint8, not float32"),
    (np.zeros((240, 320), dtype=np.uint8), "must be H x W x 3"),
    (np.zeros((0, 0, 3), dtype=np.uint8), "smaller than one 16x32 window"),
])
def test_bad_input_gets_a_clear_error(recognizer, bad, message):
    with pytest.raises(ValueError, match=message):
        recognizer.detect(bad)
