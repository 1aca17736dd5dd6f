"""The toe-step rule where other K values and toe lengths are planned: sweeps and draws."""

from __future__ import annotations

import pytest
from test_predict_uncertainty import _files, _predict, _toe_with
from test_predict_uncertainty import gait as gait  # the fixture: 2 steps at dt 10 ms
from test_sweep_design import write_design

from toeid.errors import ParameterError
from toeid.sweep import prepare_inputs, read_design
from toeid.sweep.evaluate import evaluate_point
from toeid.sweep.row import PointStatus

# J 1.906e-4 kg·m²: dt 10 ms shows the toe up to K = J·(2π/(10·dt))² = 0.7525 N·m/rad


def test_a_sweep_point_too_stiff_for_the_step_is_an_error_row_with_the_reason(tmp_path):
    inputs = prepare_inputs(read_design(write_design(tmp_path, {"stiffness": [0.6938, 0.8]})))
    assert evaluate_point(inputs, {"stiffness": 0.7}).status is not PointStatus.ERROR
    row = evaluate_point(inputs, {"stiffness": 0.8})
    assert row.status is PointStatus.ERROR
    for part in ("a step of 0.01 s is too coarse", "K 0.8 N·m/rad", "use dt <= 0.00969 s"):
        assert part in row.message


def test_an_uncertainty_draw_too_stiff_for_the_step_is_named_as_a_draw(tmp_path, gait):
    toe, tr = _files(tmp_path, toe=_toe_with(stiffness_sd=0.3, damping_sd=2e-5))
    with pytest.raises(ParameterError) as err:
        _predict(gait, toe, tr, uncertainty=6, seed=1, workers=1)
    message = str(err.value)
    assert message.startswith("uncertainty=6: a draw of the toe's K from the toe file's sd: ")
    assert "a step of 0.01 s is too coarse" in message and "nominal K passes" in message
    assert err.value.key == "dt"


def test_a_k_c_sweep_whose_stiffest_toe_the_step_cannot_show_is_refused_first(tmp_path, gait):
    toe, tr = _files(tmp_path)
    with pytest.raises(ParameterError) as err:
        _predict(gait, toe, tr, sweep_stiffness=(0.6938, 20.0), sweep_damping=(0.0004,))
    message = str(err.value)
    assert message.startswith(f"sweep_stiffness=20 at {gait}:dt: a step of 0.01 s is too coarse")
    assert "K 20 N·m/rad" in message and "use dt <= 0.00193 s" in message
