"""The eye: proposals, the one-vs-one model against libsvm's, reproducibility,
persistence, held-out accuracy per class, and bad input."""

import numpy as np
import pytest

from classifier.dataset import load_image, load_manifest
from classifier.evaluate import evaluate
from classifier.features import proposals
from classifier.recognizer import CLASSES, Recognizer, _fit, model_path, train, training_set


@pytest.fixture(scope="module")
def test_images():
    samples = load_manifest("test")
    return samples, [load_image(s) for s in samples]


def test_votes_equal_libsvm_predictions():
    """Recognizer.classify's one-vs-one votes over scikit-learn's coef_ rows are the
    classes libsvm itself predicts (the pair order and sign conventions hold)."""
    from sklearn.svm import SVC

    features, labels = training_set(load_manifest("train")[::6], seed=1)
    model = SVC(kernel="linear", C=0.01, class_weight="balanced",
                decision_function_shape="ovo").fit(features, labels)
    ours = _fit("svm", features, labels, 0.01, 1)
    winner, _ = ours.classify(features)
    assert np.array_equal(winner, model.predict(features))
    opencv = _fit("opencv-svm", features, labels, 0.01, 1)
    agreement = np.mean(opencv.classify(features)[0] == labels)
    assert agreement > 0.95, agreement


def test_training_is_reproducible_for_a_seed():
    subset = load_manifest("train")[::8]
    first, second = train("svm", seed=3, samples=subset), train("svm", seed=3, samples=subset)
    assert np.array_equal(first.weights, second.weights)
    assert np.array_equal(first.biases, second.biases)
    other = train("svm", seed=4, samples=subset)
    assert not np.array_equal(first.weights, other.weights)


@pytest.mark.slow
def test_the_committed_model_is_the_one_training_makes():
    """data/models/svm.npz is committed, so that a fresh clone's first run (and `make
    test`'s start, before its workers) need not train it: 20 s on one core.  Training
    again from data/images gives it back (byte for byte on the machine that made it; the
    tolerance is for another CPU's last bits in OpenCV's HOG).  `qbo train` rewrites it."""
    committed = Recognizer.load(model_path("svm"))
    trained = train("svm")
    assert (committed.method, committed.classes) == (trained.method, trained.classes)
    for name in ("weights", "biases"):
        ours, theirs = getattr(committed, name), getattr(trained, name)
        assert ours.shape == theirs.shape, (name, ours.shape, theirs.shape)
        largest = float(np.max(np.abs(ours - theirs)))
        assert np.allclose(ours, theirs, rtol=1e-4, atol=1e-6), \
            f"{name} differ by up to {largest:g}: run `qbo train` and commit data/models/svm.npz"


def test_saved_model_loads_and_answers_the_same(recognizer, test_images, tmp_path):
    recognizer.save(tmp_path / "model.npz")
    loaded = Recognizer.load(tmp_path / "model.npz")
    assert loaded.classes == CLASSES
    for image in test_images[1][:30]:
        assert loaded.detect_all(image) == recognizer.detect_all(image)


def test_a_striped_post_is_proposed_and_a_box_of_its_colour_beside_it_is_cut_away(test_images):
    """A target in front of a distractor of its own colour: the closing joins them into
    one blob, the proposal is the striped columns only."""
    samples, images = test_images
    for sample, image in zip(samples, images, strict=True):
        seen = sample.seen(sample.cls)
        if sample.case == "near" and seen is not None and seen.visible_fraction == 1.0:
            found = [p for p in proposals(image, (sample.cls,))]
            x0, _, x1, _ = seen.box
            assert any(abs(p.centre_x - (x0 + x1) / 2) < 3 for p in found), (sample.file, found)


def test_each_class_is_found_where_it_stands_and_not_taken_for_another(recognizer, test_images):
    samples, images = test_images
    pair = next(i for i, s in enumerate(samples) if s.case == "pair")
    answer = recognizer.detect_all(images[pair])
    for seen in samples[pair].targets:
        assert answer[seen.name].present, (samples[pair].file, answer)
        assert abs(answer[seen.name].bearing_deg - seen.bearing_deg) < 1.5, (seen, answer)
    absent = [name for name in CLASSES[1:] if samples[pair].seen(name) is None]
    assert all(not answer[name].present for name in absent), answer
    empty = next(i for i, s in enumerate(samples) if s.case == "empty")
    assert not any(d.present for d in recognizer.detect_all(images[empty]).values())


def test_one_class_answers_as_all_classes_do(recognizer, test_images):
    """The same windows, classified in a batch of another size: equal but for the
    score's last float32 digits."""
    for sample, image in zip(*test_images, strict=True):
        if sample.case in ("pair", "hiding", "distractors"):
            one, every = recognizer.detect(image, sample.cls), \
                recognizer.detect_all(image)[sample.cls]
            assert (one.present, one.bearing_deg, one.box) == \
                (every.present, every.bearing_deg, every.box), sample.file
            assert one.score == pytest.approx(every.score, rel=1e-5), sample.file


def test_held_out_accuracy_per_class_meets_the_goals(recognizer):
    report = evaluate(recognizer)
    for name, result in report.classes.items():
        assert result.accuracy >= 0.95, (name, result.by_case)
        assert result.bearing_error_median_deg <= 1.0, (name, result)
    assert report.confusion_between_targets <= 0.02, report.confusion
    assert sum(report.confusion["none"].values()) > 0  # the empty images are counted


@pytest.mark.parametrize("bad, message", [
    ([[1, 2, 3]], "must be a numpy array, not list"),
    (np.zeros((240, 320, 3), dtype=np.float32), "must be uint8, not float32"),
    (np.zeros((240, 320), dtype=np.uint8), "must be H x W x 3"),
    (np.zeros((0, 0, 3), dtype=np.uint8), "smaller than one 16x32 window"),
])
def test_bad_input_gets_a_clear_error(recognizer, bad, message):
    with pytest.raises(ValueError, match=message):
        recognizer.detect(bad)


def test_an_unknown_class_gets_a_clear_error(recognizer):
    with pytest.raises(ValueError, match="knows no target 'purple'; it knows red, blue, green"):
        recognizer.detect(np.zeros((240, 320, 3), dtype=np.uint8), "purple")
