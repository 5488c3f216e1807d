"""The closed loop from Python: a loop of `Rod` and `Controller` is `run`'s in-process loop
bit for bit, and `run` returns `harness run --mode in-process`'s numbers."""

import csv
import subprocess

import numpy as np
import pytest

import cyberoctopus as co

# The paper's reach, shortened: 0.3 s of the first target, then 0.1 s of the mouth.
SHORT_REACH = {
    "name": "short-reach",
    "duration": 0.4,
    "phases": [
        {"start": 0.0, "reach": [0.10, 0.12]},
        {"start": 0.3, "reach": [0.00, 0.04]},
    ],
}


def test_a_python_loop_is_runs_loop_bit_for_bit():
    series, summary = co.run(SHORT_REACH)
    designs = [co.design.reach(p["reach"], check=False) for p in SHORT_REACH["phases"]]
    rod, law = co.Rod(), co.Controller(designs[0])
    hold = 100  # plant steps of 1e-5 s in a control period of 1 ms
    tips, us = [], []
    for k in range(len(series["t"])):
        if k == 300:
            law.set_design(designs[1])
        answer = law.step(rod.state)
        rod.set_activations(answer.activations)
        tips.append(rod.tip)
        us.append(answer.activations)
        rod.step(hold)
    assert np.array_equal(np.array(us), series["activations"])
    assert np.array_equal(np.array(tips), series["tip"])
    assert summary["phases"][1]["final_tip"] == rod.tip.tolist()
    assert summary["control_steps"] == 400 and set(series["qp_status"]) == {"converged"}


def test_run_is_harness_runs_in_process_numbers(bin_dir, root, tmp_path):
    scenario = tmp_path / "short.toml"
    scenario.write_text(
        'name = "short"\nduration = 0.2\n\n[[phases]]\nstart = 0.0\nreach = [0.10, 0.12]\n'
    )
    out = tmp_path / "out"
    subprocess.run(
        [str(bin_dir / "harness"), "run", str(scenario), "--mode", "in-process",
         "--out", str(out), "--quiet"],
        check=True,
    )
    with open(out / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    series, summary = co.run(scenario)
    assert len(rows) == len(series["t"]) == 200
    assert [float(r["t"]) for r in rows] == series["t"].tolist()
    assert [float(r["tip_x"]) for r in rows] == series["tip"][:, 0].tolist()
    assert [float(r["u_LMt1"]) for r in rows] == series["activations"][:, 0].tolist()
    assert [float(r["error_norm"]) for r in rows] == series["error_norm"].tolist()
    assert [r["qp_status"] for r in rows] == series["qp_status"]
    import json

    written = json.loads((out / "summary.json").read_text())
    for key in ("final_tip", "design_tip", "alpha", "final_to_design_distance"):
        assert summary["phases"][0][key] == written["phases"][0][key], key
    assert summary["mode"] == "in-process"


@pytest.mark.parametrize(
    "scenario, match",
    [
        ({"duration": 1.0}, "phases"),
        ({**SHORT_REACH, "colour": "red"}, "colour"),
        ({**SHORT_REACH, "duration": float("nan")}, "malformed"),
        ({**SHORT_REACH, "duration": -1.0}, "duration"),
        ("no/such/scenario.toml", "cannot read"),
    ],
)
def test_bad_scenarios_raise_scenario_errors(scenario, match):
    with pytest.raises(co.ScenarioError, match=match):
        co.run(scenario)


def test_a_dict_may_hold_numpy_numbers():
    scenario = {**SHORT_REACH, "duration": np.float64(0.05), "phases": [
        {"start": np.int64(0), "reach": np.array([0.1, 0.12])}]}
    series, _ = co.run(scenario)
    assert series["activations"].shape == (50, 12)


def test_the_integral_action_from_python_is_runs():
    scenario = {**SHORT_REACH, "duration": 0.2, "phases": SHORT_REACH["phases"][:1],
                "integral": {"enabled": True, "gain": 50.0}}
    series, summary = co.run(scenario)
    law = co.Controller(co.design.reach([0.10, 0.12]), integral=50.0)
    rod = co.Rod()
    us = []
    for _ in range(200):
        u = law.step(rod.state).activations
        rod.set_activations(u)
        us.append(u)
        rod.step(100)
    assert np.array_equal(np.array(us), series["activations"])
    largest, resets = law.integral
    assert largest > 0.0 and resets == 0 == summary["integral"]["resets"]
    assert co.Controller(co.design.reach([0.10, 0.12])).integral is None


@pytest.mark.parametrize(
    "make, name",
    [
        (lambda d: co.Controller(d).step(co.Rod(elements=50).state), "`state`"),
        (lambda d: co.Controller(d, integral=-1.0), "`integral`"),
        (lambda d: co.Controller(d, integral=1e9), "`integral`"),
        (lambda d: co.Controller(d, couple_weight=float("nan")), "`couple_weight`"),
    ],
)
def test_bad_controller_arguments_are_value_errors(make, name):
    with pytest.raises(ValueError, match=name):
        make(co.design.reach([0.10, 0.12]))
