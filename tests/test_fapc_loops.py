"""The FAPC on the lockstep emulator: the prediction takes the link's delay out, the adaptation the motor's mismatch."""
import pytest

from host.control.config import load_controller_config
from host.eval.runner import run_case
from host.robot import load_robot

ROBOT = load_robot()
CFG = load_controller_config()


def _rms_cm(controller: str, scenario: str, disturbance: str) -> float:
    metrics, _, _ = run_case(controller, scenario, disturbance, ROBOT, CFG, seed=1)
    return metrics["rms_xtrack_cm"]


def test_with_60_ms_each_way_the_figure_eight_is_tracked_as_without():
    """The reference model answers the commands when they act (sample plus delay), as the measured
    speed does; with the model's input taken when it was computed, v_m ran ahead of the wheels by
    the round trip, and the feedback on e fought a delay that the prediction had already covered
    (0.43 cm here, against 0.16 without the delay; now 0.18 and 0.14)."""
    assert _rms_cm("fapc", "figure8", "delay-60ms") < 1.5 * _rms_cm("fapc", "figure8", "none")


@pytest.mark.parametrize("disturbance", ["gain-40%", "gain+40%"])
def test_against_a_motor_gain_mismatch_the_adaptation_beats_the_pids_integral(disturbance):
    """Composite adaptation: the observers' bias drives (18) even while the feedback holds e small
    (measured: FAPC 0.46 and 0.30 cm on the ellipse, the PID 1.15 and 0.62)."""
    assert _rms_cm("fapc", "ellipse", disturbance) < 0.6 * _rms_cm("pid", "ellipse", disturbance)


def test_the_slip_creep_costs_every_controller_the_same_because_no_encoder_sees_it():
    """The 3 % creep scales the true path against the odometry: on the ellipse that is ~3 % of its
    size, whatever the controller, open loop included (docs/control.md: why the ratio target of
    issue 4 cannot hold under the combined disturbances on the curved paths)."""
    fapc, open_loop = _rms_cm("fapc", "ellipse", "wheel-slip"), _rms_cm("open", "ellipse", "wheel-slip")
    assert fapc > 2.0 and open_loop > 2.0
    assert abs(fapc - open_loop) < 0.1 * open_loop
