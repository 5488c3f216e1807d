"""The plant's step from Python, beside the Rust benchmark's cases and PyElastica's rod.

    python python/benches/step.py

`Rod.step(1000)` in a loop, per step, for `cargo bench -p plant --bench step`'s three cases
(the same bent start, restored every 10,000 steps), then a PyElastica 1.0 `CosseratRod` of the
same arm (100 elements, clamped, damped, Δt = 1e-5 s) per `PositionVerlet` step, bare and
with this arm's muscles as its forcing. Each figure is the best of five repeats.
"""

import time

import numpy as np

import cyberoctopus as co

ACTIVE = np.array([0.0, 0.8, 0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.5, 0.0, 0.0])
RESTART = 10  # calls of step(1000) between returns to the bent state
REPEATS = 5


def bent_rod(hill: bool, u: np.ndarray) -> co.Rod:
    rod = co.Rod(hill=hill)
    bend = np.zeros(12)
    bend[1], bend[6], bend[9] = 0.8, 0.3, 0.5
    rod.set_activations(bend)
    rod.step(5000)
    rod.set_activations(u)
    return rod


def ours(hill: bool, u: np.ndarray, calls: int) -> float:
    rod = bent_rod(hill, u)
    start = rod.state
    best = np.inf
    for _ in range(REPEATS):
        began = time.perf_counter()
        for k in range(calls):
            if k % RESTART == 0:
                rod.set_state(start)
            rod.step(1000)
        best = min(best, (time.perf_counter() - began) / (calls * 1000))
    return best


def pyelastica(muscles: bool, steps: int) -> float:
    import elastica as ea

    from cyberoctopus import elastica as ce

    class Sim(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
        pass

    sim, rod = Sim(), ce.arm_rod(100)
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    if muscles:
        u = ce.Activations(ACTIVE.copy())
        sim.add_forcing_to(rod).using(ce.MuscleForcing, activations=u, hill=True)
    sim.dampen(rod).using(ea.AnalyticalLinearDamper, uniform_damping_constant=8.0, time_step=1e-5)
    sim.finalize()
    stepper, t = ea.PositionVerlet(), np.float64(0.0)
    for _ in range(200):  # compile (numba) and warm up
        t = stepper.step(sim, t, 1e-5)
    best = np.inf
    for _ in range(REPEATS):
        began = time.perf_counter()
        for _ in range(steps):
            t = stepper.step(sim, t, 1e-5)
        best = min(best, (time.perf_counter() - began) / steps)
    return best


def main() -> None:
    print("per plant step, N = 100, best of 5")
    for name, hill, u in (
        ("passive", False, np.zeros(12)),
        ("muscles_hill_off", False, ACTIVE),
        ("muscles_hill_on", True, ACTIVE),
    ):
        print(f"  cyberoctopus.Rod.step(1000), {name:<17} {ours(hill, u, 200) * 1e6:8.3f} µs")
    try:
        bare = pyelastica(False, 2000)
        driven = pyelastica(True, 1000)
    except ImportError:
        print("  PyElastica: not installed (pip install ./python[elastica])")
        return
    print(f"  PyElastica CosseratRod, bare                {bare * 1e6:8.3f} µs")
    print(f"  PyElastica CosseratRod, with MuscleForcing  {driven * 1e6:8.3f} µs")


if __name__ == "__main__":
    main()
