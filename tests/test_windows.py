import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sktactile.preprocessing import make_windows, train_test_split_trials, window_starts


def test_default_paper_sizes():
    trials = np.random.default_rng(0).normal(size=(2, 600, 39))
    w = make_windows(trials)
    # 600 - 450 + 1 = 151 windows per trial
    assert w.X.shape == (302, 150, 39) and w.y.shape == (302, 300, 39)
    np.testing.assert_array_equal(w.X[151], trials[1, :150])
    np.testing.assert_array_equal(w.y[150], trials[0, 300:600])
    assert w.audio is None
    assert w.groups.tolist() == [0] * 151 + [1] * 151


def test_audio_alignment_16k():
    n_steps = 500
    # audio sample value = its own index: the clip tells which samples were taken
    audio = np.tile(np.arange(n_steps * 160, dtype=np.float32), (2, 1))
    trials = np.zeros((2, n_steps, 3))
    w = make_windows(trials, stride=25, audio=audio, audio_rate=16000, horizon=300)
    assert w.audio.shape == (w.X.shape[0], 24000) and w.audio.dtype == np.float32
    # window starting at step 25: primer ends at step 175 = 1.75 s = sample 28000
    k = int(np.flatnonzero(w.start == 25)[0])
    assert w.audio[k, 0] == 28000 - 24000 and w.audio[k, -1] == 27999


def test_groups_and_lists_of_unequal_trials():
    trials = [np.zeros((10, 2)), np.ones((4, 2)), 2 * np.ones((7, 2))]
    w = make_windows(trials, n_primer=3, horizon=3, groups=["a", "b", "c"])
    assert w.groups.tolist() == ["a"] * 5 + ["c"] * 2
    assert w.trial.tolist() == [0] * 5 + [2] * 2
    assert w.start.tolist() == [0, 1, 2, 3, 4, 0, 1]


def test_window_errors():
    with pytest.raises(ValueError, match=r"No window of n_primer \+ horizon = 450.*\[100\]"):
        make_windows(np.zeros((1, 100, 2)))
    with pytest.raises(ValueError, match="audio_rate is required"):
        make_windows(np.zeros((1, 500, 2)), audio=np.zeros((1, 80000)))
    with pytest.raises(ValueError, match="audio of trial 0 has 100 samples"):
        make_windows(np.zeros((1, 500, 2)), audio=np.zeros((1, 100)), audio_rate=16000)
    with pytest.raises(ValueError, match="one 1-D track per trial"):
        make_windows(np.zeros((2, 500, 2)), audio=np.zeros((1, 80000)), audio_rate=16000)
    with pytest.raises(ValueError, match="3-D array"):
        make_windows(np.zeros((500, 2)))
    with pytest.raises(ValueError, match="stride must be an integer >= 1"):
        make_windows(np.zeros((1, 500, 2)), stride=0)
    with pytest.raises(ValueError, match="same number of channels"):
        make_windows([np.zeros((500, 2)), np.zeros((500, 3))])
    with pytest.raises(ValueError, match="one label per trial"):
        make_windows(np.zeros((2, 500, 2)), groups=[0])


@settings(max_examples=60, deadline=None)
@given(
    lengths=st.lists(st.integers(0, 40), min_size=1, max_size=4),
    n_primer=st.integers(1, 10),
    horizon=st.integers(0, 10),
    stride=st.integers(1, 7),
    audio_rate=st.sampled_from([100, 300, 1000, 441]),
    tactile_rate=st.sampled_from([100, 50]),
)
def test_property_window_arithmetic(lengths, n_primer, horizon, stride, audio_rate, tactile_rate):
    ratio = audio_rate / tactile_rate
    trials = [np.arange(n * 2.0).reshape(n, 2) + 1000 * k for k, n in enumerate(lengths)]
    audio = [np.arange(int(np.ceil(n * ratio))) + 10**6 * k for k, n in enumerate(lengths)]
    expected = [max(0, (n - n_primer - horizon) // stride + 1) for n in lengths]
    for n, e in zip(lengths, expected, strict=True):
        assert window_starts(n, n_primer=n_primer, horizon=horizon, stride=stride).size == e
    if sum(expected) == 0:
        with pytest.raises(ValueError, match="No window"):
            make_windows(trials, n_primer=n_primer, horizon=horizon, stride=stride)
        return
    w = make_windows(
        trials,
        n_primer=n_primer,
        horizon=horizon,
        stride=stride,
        audio=audio,
        audio_rate=audio_rate,
        tactile_rate=tactile_rate,
    )
    assert w.X.shape == (sum(expected), n_primer, 2) and w.y.shape == (sum(expected), horizon, 2)
    assert np.bincount(w.trial, minlength=len(lengths)).tolist() == expected
    n_clip = round(n_primer * ratio)
    for i in range(w.X.shape[0]):
        k, s = w.trial[i], w.start[i]
        assert s % stride == 0 and s + n_primer + horizon <= lengths[k]
        full = np.concatenate([w.X[i], w.y[i]])
        np.testing.assert_array_equal(full, trials[k][s : s + n_primer + horizon])
        end = round((s + n_primer) * ratio)
        np.testing.assert_array_equal(w.audio[i], audio[k][end - n_clip : end])


@settings(max_examples=40, deadline=None)
@given(
    sizes=st.lists(st.integers(2, 9), min_size=1, max_size=4),
    test_size=st.floats(0.05, 0.95),
    seed=st.integers(0, 1000),
)
def test_property_split_by_group(sizes, test_size, seed):
    groups = np.repeat(np.arange(len(sizes)), sizes)
    train, test = train_test_split_trials(
        groups.size, groups=groups, test_size=test_size, random_state=seed
    )
    assert np.intersect1d(train, test).size == 0
    np.testing.assert_array_equal(np.sort(np.concatenate([train, test])), np.arange(groups.size))
    for g, n in enumerate(sizes):
        n_test = np.sum(groups[test] == g)
        assert n_test == min(int(np.ceil(test_size * n)), n - 1) and n_test >= 1
    again = train_test_split_trials(
        groups.size, groups=groups, test_size=test_size, random_state=seed
    )
    np.testing.assert_array_equal(again[1], test)


def test_split_paper_and_errors():
    groups = np.repeat(["water", "slurry", "rice", "gummies"], 4)
    train, test = train_test_split_trials(16, groups=groups, random_state=0)
    assert train.size == test.size == 8
    for m in ["water", "slurry", "rice", "gummies"]:
        assert np.sum(groups[test] == m) == 2
    with pytest.raises(ValueError, match="group 'b' has 1 trial"):
        train_test_split_trials(3, groups=["a", "a", "b"])
    with pytest.raises(ValueError, match="test_size"):
        train_test_split_trials(4, test_size=1.0)
