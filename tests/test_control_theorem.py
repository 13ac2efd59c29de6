"""Theorem 1 in simulation: on the mismatch scenarios V(t) is ultimately bounded and the estimates stay
inside the projection set."""
import pytest

from host.control.config import load_controller_config
from host.eval.theorem import inside_projection, lyapunov_trace, summary
from host.robot import load_robot

ROBOT = load_robot()
CFG = load_controller_config()


@pytest.mark.parametrize("disturbance", ["gain-40%", "gain+40%", "dead-zone-15%"])
def test_v_is_ultimately_bounded_and_estimates_stay_projected(disturbance):
    times, values, estimates, settings, metrics = lyapunov_trace(ROBOT, CFG, "ellipse", disturbance)
    s = summary(times, values, transient_s=2.0)
    assert s["finite"]
    # The stated bound: after the 2 s transient V never exceeds its start, when the whole parameter
    # mismatch was in it. Theorem 1 promises ultimate boundedness, not convergence to the true
    # parameters (the leakage and the dead-zone/gain ambiguity at one operating point forbid it).
    assert s["v_max_after_transient"] <= s["v_initial"]
    assert s["v_final"] <= s["v_initial"]
    assert inside_projection(estimates, settings)
    assert metrics["rms_xtrack_cm"] < 3.0
