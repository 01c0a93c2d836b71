"""Round trip with python-control. Skipped, visibly, when python-control is not installed;
under CI=true its absence is a failure (.ci/run installs it)."""

import os

import numpy as np
import pytest

import pumpgrind as pg

if os.environ.get("CI") == "true":
    import control  # noqa: F401  (CI must have it: an ImportError fails the run)
else:
    try:
        import control
    except ImportError:
        pytest.skip(
            "python-control is not installed (pip install control); CI installs it",
            allow_module_level=True,
        )


def test_to_control_and_back_keeps_the_coefficients():
    p = pg.plant(80, 100)
    sys = pg.to_control(p.position)
    assert isinstance(sys, control.TransferFunction)
    back = pg.from_control(sys)
    assert back.num.tolist() == p.position.num.tolist()
    assert back.den.tolist() == p.position.den.tolist()
    assert back.num.dtype == np.float64


def test_functions_accept_a_control_transfer_function():
    sys = control.tf([1, 5, 5], [1, 1.65, 5, 6.5, 2])
    assert pg.step_info(sys) == pg.step_info([1, 5, 5], [1, 1.65, 5, 6.5, 2])
    assert pg.margins(sys) == pg.margins([1, 5, 5], [1, 1.65, 5, 6.5, 2])
    assert pg.hurwitz(sys) == pg.hurwitz([1, 5, 5], [1, 1.65, 5, 6.5, 2])


def test_the_step_response_agrees_with_python_control():
    # The tuned D = 80/L = 100 position loop, closed with unity feedback, on pumpgrind's grid.
    p = pg.plant(80, 100)
    g = pg.tune(p)[0]["pid"]
    cl = pg.closed_loop(p.position, pid=(g["kp"], g["ki"], g["kd"], g["tf"]))
    t, y = pg.step(cl)
    ref = control.step_response(pg.to_control(cl), T=t)
    assert np.max(np.abs(np.squeeze(ref.outputs) - y)) < 1e-6
    # python-control's step_info reads the sampled response: close to the exact metrics.
    info = control.step_info(pg.to_control(cl), T=np.linspace(0, 10, 20001))
    exact = pg.step_info(cl)
    assert info["SettlingTime"] == pytest.approx(exact["settling_time"], rel=1e-3)
    assert info["Overshoot"] == pytest.approx(exact["overshoot"], abs=1e-2)


def test_from_control_refuses_a_mimo_system():
    mimo = control.tf([[[1], [1]]], [[[1, 1], [1, 2]]])
    with pytest.raises(pg.PumpgrindInputError, match="SISO"):
        pg.from_control(mimo)
