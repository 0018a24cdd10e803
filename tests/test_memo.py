"""The memo of pieces shared by designs (`hlddc_opt._memo`): keys by content, scope, pickling."""

import pickle

import control as ct
import numpy as np
import pytest

import hlddc_opt as ho
from hlddc_opt._memo import fingerprint, shared_call, sharing


def test_keys_follow_the_content_of_data_and_models():
    w = np.logspace(-1, 2, 50)
    a = ho.FrequencyData.from_model(ct.tf([1], [1, 1]), w)
    b = ho.FrequencyData.from_model(ct.tf([1], [1, 1]), w.copy())
    assert fingerprint(a) == fingerprint(b)  # equal content, other objects
    assert fingerprint(a) != fingerprint(a.with_response(a.siso, unstable_poles=1))
    assert fingerprint(a) != fingerprint(a.with_response(a.siso * (1 + 2**-52)))
    g = ct.tf([1, 2], [1, 3, 4], 0.5)
    assert fingerprint(g) == fingerprint(ct.tf([1, 2], [1, 3, 4], 0.5))
    assert fingerprint(g) != fingerprint(ct.tf([1, 2], [1, 3, 4], 0.25))
    assert fingerprint(ct.ss(g)) != fingerprint(g)
    assert fingerprint((1, "auto")) != fingerprint((1.0, "auto"))
    assert fingerprint(np.float64(0.9)) == fingerprint(0.9)
    with pytest.raises(TypeError, match="cannot key"):
        fingerprint(object())


def test_shared_calls_compute_once_inside_a_block_only():
    calls = []

    def f(x, *, k=1):
        calls.append((x, k))
        return [x * k]

    assert shared_call(f, 2) == [2]
    assert shared_call(f, 2) == [2]
    assert len(calls) == 2  # no memo outside a block
    with sharing() as memo:
        first = shared_call(f, np.arange(3.0), k=2)
        again = shared_call(f, np.arange(3.0), k=2)
        assert again is first
        shared_call(f, np.arange(3.0), k=3)
        with sharing(enabled=False) as off:
            assert off is None
            shared_call(f, np.arange(3.0), k=2)
    assert (len(calls), len(memo), memo.hits) == (5, 2, 1)
    with sharing(memo):
        # an argument that cannot be keyed: computed, not kept
        assert shared_call(type, object()) is object
        assert len(memo) == 2


def test_a_memo_pickles_with_the_pieces_that_pickle():
    w = np.logspace(-1, 2, 50)
    data = ho.FrequencyData.from_model(ct.tf([1], [1, 1]), w)
    with sharing() as memo:
        pd, _ = ho.loop_plant(data, 0.5, n=100)
        shared_call(ct.ss, [[-1.0]], [[1.0]], [[1.0]], [[0.0]])  # does not pickle
    assert len(memo) == 2
    copy = pickle.loads(pickle.dumps(memo))
    assert len(copy) == 1
    with sharing(copy):
        again, _ = ho.loop_plant(data, 0.5, n=100)
    assert copy.hits == 1
    assert np.array_equal(again.response, pd.response)
