"""A job in a forked child gives the inline result, and the inline job's errors."""

from __future__ import annotations

import numpy as np
import pytest

from toeid.background import Background
from toeid.errors import DataError


def test_background_result_equals_the_inline_result():
    values = np.random.default_rng(1).normal(size=(200, 7))
    job = Background(lambda: np.linalg.svd(values)[1])
    np.testing.assert_array_equal(job.result(), np.linalg.svd(values)[1])
    inline = Background(lambda: values.sum(), parallel=False)
    assert inline.result() == values.sum()


def test_a_toeid_error_in_the_child_is_raised_in_the_caller():
    def fail() -> None:
        raise DataError("sample 3: bad contact label 'fly'")

    with pytest.raises(DataError, match="sample 3: bad contact label"):
        Background(fail).result()
    with pytest.raises(RuntimeError, match="ZeroDivisionError"):
        Background(lambda: 1 / 0).result()


def test_a_cancelled_job_leaves_no_child():
    import time

    job = Background(lambda: time.sleep(30))
    job.cancel()
    assert job._proc is None
