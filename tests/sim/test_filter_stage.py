"""The Python filter stage of simulate(): non-affine filters run in the Python loop, and an
affine filter gives the same run there as in the compiled stage."""

import numpy as np
import pytest

from pendulab import params as P
from pendulab.control import LQRController
from pendulab.errors import OptionError
from pendulab.filters import KalmanFilter, LowPass, is_affine
from pendulab.sim import SimulationError, simulate

X0 = [np.pi - 0.05, 0.05, 0.0, 0.0]
NOISE = [0.002, 0.002, 0.05, 0.05]


class PythonOnly:
    """An affine filter seen through the bare contract (no matrices): the Python stage."""

    def __init__(self, inner) -> None:
        self.inner, self.name = inner, inner.name

    def reset(self, x0) -> None:
        self.inner.reset(x0)

    def __call__(self, x_meas, u_prev=(0.0, 0.0)):
        return self.inner(x_meas, u_prev)


@pytest.fixture(scope="module")
def plant():
    return P.load("M2.1", robot="pendubot")


@pytest.mark.parametrize("make", [lambda p: LowPass([1, 1, 0.3, 0.3]),
                                  lambda p: KalmanFilter(p, 2e-3, R_meas=np.square(NOISE))])
@pytest.mark.parametrize("control_dt", [None, 4e-3])
def test_python_stage_agrees_with_the_compiled_stage(plant, make, control_dt):
    assert not is_affine(PythonOnly(make(plant))) and is_affine(make(plant))
    runs = [simulate(plant, LQRController(plant), X0, 2.0, 2e-3, control_dt=control_dt,
                     meas_noise=NOISE, torque_noise=[0.05, 0.05], filter=f, seed=4)
            for f in (make(plant), PythonOnly(make(plant)))]
    compiled, python = runs
    assert compiled.meta["compiled"] and not python.meta["compiled"]
    np.testing.assert_allclose(python.x_meas, compiled.x_meas, rtol=0, atol=1e-9)
    np.testing.assert_allclose(python.x_est, compiled.x_est, rtol=0, atol=1e-9)
    np.testing.assert_allclose(python.x, compiled.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(python.u, compiled.u, rtol=0, atol=1e-9)


def test_a_non_affine_filter_cannot_run_compiled(plant):
    with pytest.raises(OptionError, match="cannot run compiled: the filter lowpass is not "
                                          "affine"):
        simulate(plant, LQRController(plant), X0, 0.1, 2e-3, filter=PythonOnly(LowPass(0.3)),
                 compiled=True)


def test_a_filter_error_is_a_failed_run_with_its_partial_result(plant):
    class Breaks(PythonOnly):
        def __call__(self, x_meas, u_prev=(0.0, 0.0)):
            if np.abs(u_prev).max() > 0:
                raise RuntimeError("overflow")
            return super().__call__(x_meas, u_prev)

    with pytest.raises(SimulationError, match="filter lowpass failed at t = 0.002 s: "
                                              "RuntimeError: overflow") as info:
        simulate(plant, LQRController(plant), X0, 0.1, 2e-3, filter=Breaks(LowPass(0.3)))
    assert len(info.value.partial.t) == 1


def test_a_filter_that_breaks_the_contract_is_refused(plant):
    with pytest.raises(OptionError, match="filter must be an online filter"):
        simulate(plant, LQRController(plant), X0, 0.1, 2e-3, filter=np.eye(4))

    class Short(PythonOnly):
        def __call__(self, x_meas, u_prev=(0.0, 0.0)):
            return np.zeros(3)

    with pytest.raises(SimulationError, match="filter lowpass failed"):
        simulate(plant, LQRController(plant), X0, 0.1, 2e-3, filter=Short(LowPass(0.3)))
