"""The static design from Python is `harness design`'s, bit for bit; its status is an
enum; a failed design raises unless asked not to."""

import numpy as np
import pytest

import cyberoctopus as co


def test_reach_is_harness_design_bit_for_bit(command_json):
    cli = command_json("harness", "design", "reach", "--target", "0.1,0.12")
    d = co.design.reach([0.1, 0.12])
    assert d.alpha.tolist() == cli["alpha"]
    assert d.tip.tolist() == cli["tip"]
    assert d.cost == cli["cost"] and d.iterations == cli["iterations"]
    assert d.status is co.DesignStatus.CONVERGED and d.status.label == cli["status"]
    assert d.reached and d.min_clearance is None


def test_the_mouth_at_the_tables_strength_is_designed_but_not_reached(command_json):
    cli = command_json("harness", "design", "reach", "--target", "0,0.04", "--strength", "1")
    d = co.design.reach((0.0, 0.04))
    assert d.alpha.tolist() == cli["alpha"]
    # Out of the muscles' reach: 30.7 mm away, a converged design that does not reach
    # (measured 30.692 mm: 8e-6 m from 30.7).
    assert d.converged and not d.reached
    assert abs(d.tip_distance - 0.0307) < 5e-5


def test_grasp_is_harness_design_bit_for_bit(command_json):
    cli = command_json("harness", "design", "grasp", "--hill", "off")
    d = co.design.grasp([0.06, 0.05], 0.02, hill=False)
    assert d.alpha.tolist() == cli["alpha"]
    assert d.min_clearance == cli["min_clearance"]
    shape = d.shape
    assert shape.positions.shape == (co.ELEMENTS, 2)
    # The shape's last node and the evaluation's tip come from two integrations of the same
    # strains: equal to round-off (measured 2.8e-17 m).
    assert np.allclose(shape.tip, d.tip, rtol=0, atol=2e-16)
    assert d.nu.shape == (co.ELEMENTS, 2) and d.kappa.shape == (co.ELEMENTS,)


def test_a_failed_design_raises_naming_its_status_unless_asked_not_to():
    # A disc pressed onto the straight arm's middle with one start cannot be wrapped
    # without penetrating it.
    args = ([0.1, 0.0], 0.05)
    with pytest.raises(co.DesignError, match="infeasible"):
        co.design.grasp(*args, starts=1)
    d = co.design.grasp(*args, starts=1, check=False)
    assert d.status is co.DesignStatus.INFEASIBLE and not d.converged


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: co.design.reach([np.nan, 0.1]), "`target`"),
        (lambda: co.design.reach([0.1, 0.1, 0.1]), "`target`"),
        (lambda: co.design.reach([0.1, 0.1], strength=-1), "`strength`"),
        (lambda: co.design.reach([0.1, 0.1], starts=0), "`starts`"),
        (lambda: co.design.grasp("xy", 0.02), "`centre`"),
    ],
)
def test_bad_requests_are_value_errors(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_far_targets_are_refused_with_the_clis_message():
    with pytest.raises(ValueError, match="rest lengths"):
        co.design.reach([10.0, 0.0])
