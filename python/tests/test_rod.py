"""The plant from Python: its defaults and numbers are `plant simulate`'s, its state round
trips, and bad arrays are ValueErrors naming the argument."""

import numpy as np
import pytest

import cyberoctopus as co


def test_defaults_and_numbers_are_plant_simulates(command_json):
    # The same defaults (N, Δt, Hill, damping) and the same kernels: bit for bit.
    u = [0.0] * 12
    u[1] = 1.0
    activations = ",".join(map(str, u))
    cli = command_json("plant", "simulate", "--duration", "0.05", "--activations", activations)
    rod = co.Rod()
    assert (rod.elements, rod.dt) == (co.ELEMENTS, 1e-5)
    rod.set_activations(u)
    rod.step(5000)
    assert rod.tip.tolist() == cli["tip"]
    assert sum(rod.energy()) == cli["energy"]
    assert rod.time == cli["time"]


def test_options_are_plant_simulates(command_json):
    cli = command_json(
        "plant", "simulate",
        "--duration", "0.02",
        "--hill", "off",
        "--damping", "3",
        "--tip-force", "0,-0.01",
        "--activations", "0,0,0,0,0.5,0,0,0,0,0,0,0",
    )
    rod = co.Rod(hill=False, damping=3.0, tip_force=[0.0, -0.01])
    rod.set_activations([0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0, 0, 0])
    rod.step(2000)
    assert rod.tip.tolist() == cli["tip"]


def test_state_round_trips():
    rod = co.Rod()
    rod.set_activations(np.full(12, 0.3))
    rod.step(3000)
    s = rod.state
    assert s.positions.shape == (100, 2) and s.thetas.shape == (100,)
    assert np.array_equal(s.tip, rod.tip)
    copy = co.State(s.positions, s.velocities, s.thetas, s.omegas)
    other = co.Rod()
    other.set_state(copy)
    for name in ("positions", "velocities", "thetas", "omegas"):
        assert np.array_equal(getattr(other.state, name), getattr(s, name)), name
    # The same state and activations step to the same state.
    other.set_activations(rod.activations)
    rod.step(100)
    other.step(100)
    assert np.array_equal(other.positions, rod.positions)
    # A state is a copy: writing it leaves the rod alone.
    s.positions[:] = 0.0
    assert rod.tip[0] != 0.0


def test_the_rods_arrays_are_read_only_live_views():
    rod = co.Rod()
    p, w = rod.positions, rod.omegas
    assert np.shares_memory(p, rod.positions) and not p.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        p[0, 0] = 1.0
    before = p.copy()
    rod.set_activations([0.0, 1.0] + [0.0] * 10)  # LMt at 0.4 L0: the arm curls
    rod.step(500)
    # The same array, no copy made, shows the stepped rod.
    assert np.array_equal(p, rod.state.positions) and not np.array_equal(p, before)
    assert np.array_equal(w, rod.state.omegas) and w.any()
    # set_state writes into the same memory.
    rod.set_state(co.Rod().state)
    assert np.array_equal(p, before)
    # A view keeps its rod alive.
    del rod
    assert np.array_equal(p, before)
    assert co.Rod().velocities.shape == (100, 2) and co.Rod().thetas.shape == (100,)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda r: r.set_activations([np.nan] + [0.0] * 11), "`u`"),
        (lambda r: r.set_activations(np.zeros(11)), "`u`"),
        (lambda r: r.set_activations(np.zeros(12, dtype=complex)), "`u`"),
        (lambda r: r.set_activations(["a"] * 12), "`u`"),
        (lambda r: r.set_activations(np.full(12, 1.5)), "`u`"),
        (lambda r: co.Rod(tip_force=[0.0, np.inf]), "`tip_force`"),
        (lambda r: co.Rod(disc=[0.1, 0.1]), "`disc`"),
        (lambda r: co.Rod(strength=0.0), "`strength`"),
        (lambda r: co.Rod(damping_form="linear"), "`damping_form`"),
        (
            lambda r: co.State(np.zeros((3, 2)), np.zeros((3, 3)), np.zeros(3), np.zeros(3)),
            "`velocities`",
        ),
        (
            lambda r: co.State(np.zeros((3, 2)), np.zeros((3, 2)), np.zeros(3), [0, np.nan, 0]),
            "`omegas`",
        ),
        (lambda r: co.State(np.zeros((3, 2)), np.zeros((3, 2)), 0.0, np.zeros(3)), "`thetas`"),
    ],
)
def test_bad_arrays_are_value_errors_naming_the_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call(co.Rod())


def test_plant_errors_carry_the_rust_message():
    with pytest.raises(co.PlantError, match="time step must be positive"):
        co.Rod(dt=-1.0)
    rod = co.Rod()
    with pytest.raises(co.PlantError, match="elements"):
        rod.set_state(co.State(np.zeros((3, 2)), np.zeros((3, 2)), np.zeros(3), np.zeros(3)))
    # Too long a step blows up with a clear error, not a panic.
    fast = co.Rod(dt=1e-3)
    fast.set_activations(np.ones(12))
    with pytest.raises(co.PlantError, match="stable"):
        fast.step(1000)
