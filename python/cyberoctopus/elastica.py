"""This arm's muscles and controller on a PyElastica 1.0 ``CosseratRod``.

PyElastica's rod is 3D; the arm here moves in its x–y plane: built along +x with normal +y, its
directors are ``d1 = (−sin θ, cos θ, 0)``, ``d2 = +z`` and ``d3 = (cos θ, sin θ, 0)``, so that
``d3`` is this project's ``a`` and ``d1`` its ``b``, and in-plane rotation is about ``d2``.

- :func:`arm_rod` builds the arm of Table I as a PyElastica rod (tapered, no shear correction
  factor, as this project's model);
- :func:`state_of` reads a PyElastica rod as a :class:`cyberoctopus.State`;
- :class:`MuscleForcing` applies the twelve muscles' forces and couples, computed by this
  project's plant at the rod's own strains (Hill's law included), as a PyElastica forcing;
- :class:`ControlCallback` runs a :class:`cyberoctopus.Controller` every control period from a
  PyElastica callback, on the rod's state;
- :func:`run_reach` puts them together: the paper's reach with PyElastica as the plant.

Needs ``pyelastica`` (``pip install ./python[elastica]``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import elastica as ea
import numpy as np

from . import design as _design
from ._native import Controller, Design, Rod, State, arm_parameters

__all__ = [
    "Activations",
    "BaseSpring",
    "ControlCallback",
    "MuscleForcing",
    "arm_rod",
    "run_reach",
    "state_of",
]


def arm_rod(elements: int = 100) -> ea.CosseratRod:
    """The arm (docs/MODEL.md §1) as a straight PyElastica rod at rest along +x, from the
    origin: ``elements`` elements, the radius tapering linearly at the elements' centres.

    PyElastica multiplies the shear stiffness by a correction factor of 27/28; this project's
    model has none (its stored energy is the paper's), so the shear stiffness is set back to
    ``G A``."""
    arm = dict(arm_parameters())
    length = arm["rest_length"]
    centres = (np.arange(elements) + 0.5) * length / elements
    radius = arm["base_radius"] + (arm["tip_radius"] - arm["base_radius"]) * centres / length
    rod = ea.CosseratRod.straight_rod(
        elements,
        start=np.zeros(3),
        direction=np.array([1.0, 0.0, 0.0]),
        normal=np.array([0.0, 1.0, 0.0]),
        base_length=length,
        base_radius=radius,
        density=arm["density"],
        youngs_modulus=arm["youngs_modulus"],
        shear_modulus=arm["shear_modulus"],
    )
    area = np.pi * radius**2
    rod.shear_matrix[0, 0, :] = arm["shear_modulus"] * area
    rod.shear_matrix[1, 1, :] = arm["shear_modulus"] * area
    return rod


def state_of(rod: ea.CosseratRod) -> State:
    """The rod's state on this project's index spaces: the free nodes 1…n (m, m/s), the
    elements' angles θ of ``d3`` from lab x, unwrapped along the arm (rad), and their angular
    velocities about +z (rad/s)."""
    d3 = rod.director_collection[2]
    thetas = np.unwrap(np.arctan2(d3[1], d3[0]))
    # omega_collection is in the material frame; in the plane, about d2 = +z.
    omegas = rod.omega_collection[1] * rod.director_collection[1, 2]
    return State(
        rod.position_collection[:2, 1:].T,
        rod.velocity_collection[:2, 1:].T,
        thetas,
        omegas,
    )


@dataclass
class Activations:
    """The twelve activations in force (LMt×4, LMb×4, TM×4, in [0, 1]): what the controller's
    callback writes and the muscles' forcing reads."""

    u: np.ndarray = field(default_factory=lambda: np.zeros(12))


class MuscleForcing(ea.NoForces):
    """The twelve muscles as loads on a PyElastica rod of this arm.

    At each step this project's plant computes the muscles' stress at the rod's strains and
    rates (:meth:`cyberoctopus.Rod.muscle_stress`): a tension ``n_j`` along each element's
    ``d3`` and a couple ``m_k`` at each Voronoi point. Element j pushes node j by
    ``+n_j d3_j / e_j`` and node j+1 by ``−n_j d3_j / e_j``, and turns by
    ``m_{j+1}/ε_{j+1}³ − m_j/ε_j³`` plus its lever ``(t_j × n_j d3_j)·z l̂_j``, with ``t_j``
    its unit tangent, ``l̂_j`` its rest length and ``e``, ``ε`` the element's and the
    Voronoi point's dilatations.

    ``stress="internal"`` (the default) takes the dilatations as PyElastica does for its own
    internal stress, so that a muscle's stress and the elastic stress that balances it enter
    the balance laws alike and the rod's static shapes are this model's;
    ``stress="applied"`` sets them to 1, this project's own form (docs/MODEL.md §2), in which
    PyElastica's elastic stress, divided by them, meets undivided muscles."""

    def __init__(
        self,
        activations: Activations,
        hill: bool = True,
        strength: float = 1.0,
        stress: str = "internal",
    ) -> None:
        super().__init__()
        if stress not in ("internal", "applied"):
            raise ValueError(f'`stress` must be "internal" or "applied", got {stress!r}')
        self.activations = activations
        self.hill = hill
        self.strength = strength
        self.internal = stress == "internal"
        self._muscles: Optional[Rod] = None
        self._torque = np.zeros(0)

    def apply_forces(self, system: ea.CosseratRod, time: np.float64 = np.float64(0.0)) -> None:
        n = system.n_elems
        if self._muscles is None:
            self._muscles = Rod(elements=n, hill=self.hill, strength=self.strength)
        self._muscles.set_state(state_of(system))
        self._muscles.set_activations(self.activations.u)
        tension, couple = self._muscles.muscle_stress()
        edge = np.diff(system.position_collection[:2], axis=1)
        length = np.hypot(edge[0], edge[1])
        rest = system.rest_lengths
        e = length / rest if self.internal else np.ones(n)
        # ε³ at Voronoi points 1…n−1; point 0 is the clamp, where ε is 1.
        eps = np.ones(n)
        if self.internal:
            eps[1:] = (length[:-1] + length[1:]) / (rest[:-1] + rest[1:])
        a = system.director_collection[2, :2]
        force = tension / e * a
        system.external_forces[:2, :-1] += force
        system.external_forces[:2, 1:] -= force
        # |edge|/e is the rest length: the lever is PyElastica's (t × n) l̂ when internal.
        lever = edge[0] * force[1] - edge[1] * force[0]
        scaled = couple / eps**3
        self._torque = np.append(scaled[1:], 0.0) - scaled + lever

    def apply_torques(self, system: ea.CosseratRod, time: np.float64 = np.float64(0.0)) -> None:
        # Lab +z in the material frame is +d2 (component 1), up to d2's sign.
        system.external_torques[1] += self._torque * system.director_collection[1, 2]


class BaseSpring(ea.NoForces):
    """This project's clamp (docs/MODEL.md §2) on a rod whose base node only is fixed: the
    first element turns against the base frame through a bending spring on a half-length
    domain, a couple ``−EI(0) θ_0 / (Δs/2)`` on it. PyElastica's own clamp fixes the first
    element's director as well, which stiffens the base by half an element."""

    def __init__(self) -> None:
        super().__init__()
        arm = dict(arm_parameters())
        second_moment = np.pi * arm["base_radius"] ** 4 / 4
        self.stiffness = arm["youngs_modulus"] * second_moment
        self.rest_length = arm["rest_length"]

    def apply_torques(self, system: ea.CosseratRod, time: np.float64 = np.float64(0.0)) -> None:
        d3 = system.director_collection[2, :, 0]
        theta = np.arctan2(d3[1], d3[0])
        half = 0.5 * self.rest_length / system.n_elems
        torque = -self.stiffness * theta / half
        system.external_torques[1, 0] += torque * system.director_collection[1, 2, 0]


class ControlCallback(ea.CallBackBaseClass):
    """Runs the law every ``every`` steps (the control period over PyElastica's ``dt``) on the
    rod's state, switching designs at the phases' starts (s), and appends the time, the tip
    and the activations of each control step to ``record``'s lists (``t``, ``tip``,
    ``activations``, ``status``; PyElastica makes the callback itself, so the caller keeps
    the record). ``integral`` (a gain in 1/s) turns on the law's integral action, for steps
    ``period`` s apart on a model damped at ``damping`` 1/s."""

    def __init__(
        self,
        activations: Activations,
        phases: Sequence[Tuple[float, Design]],
        every: int,
        record: Dict[str, List],
        integral: Optional[float] = None,
        period: float = 1e-3,
        damping: float = 8.0,
    ) -> None:
        super().__init__()
        self.activations = activations
        self.phases = list(phases)
        self.every = every
        self.law = Controller(
            self.phases[0][1], integral=integral, period=period, damping=damping
        )
        self.phase = 0
        self.record = record
        for key in ("t", "tip", "activations", "status"):
            record.setdefault(key, [])

    def make_callback(self, system: ea.CosseratRod, time: np.float64, current_step: int) -> None:
        if current_step % self.every:
            return
        phase = max(p for p, (start, _) in enumerate(self.phases) if time >= start - 1e-12)
        if phase != self.phase:
            self.law.set_design(self.phases[phase][1])
            self.phase = phase
        answer = self.law.step(state_of(system))
        self.activations.u[:] = answer.activations
        self.record["t"].append(float(time))
        self.record["tip"].append(system.position_collection[:2, -1].copy())
        self.record["activations"].append(answer.activations)
        self.record["status"].append(answer.status.label)


class _Simulator(
    ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping, ea.CallBacks
):
    """A PyElastica system collection with constraints, forcing, damping and callbacks."""


def run_reach(
    targets: Sequence[Sequence[float]] = ((0.10, 0.12), (0.00, 0.04)),
    phase_duration: float = 2.0,
    *,
    elements: int = 100,
    dt: float = 1e-5,
    control_period: float = 1e-3,
    damping: float = 8.0,
    hill: bool = True,
    strength: float = 1.0,
    clamp: str = "model",
    stress: str = "internal",
    integral: Optional[float] = None,
) -> Dict[str, object]:
    """The paper's reach with PyElastica as the plant: the designs of ``targets`` (on this
    project's plant grid), each held for ``phase_duration`` s by the law, on a PyElastica rod
    of ``elements`` elements with a uniform damping rate ``damping`` (1/s, PyElastica's
    ``AnalyticalLinearDamper``). ``clamp="model"`` fixes the base node and ties the first
    element to the base frame with this project's spring (:class:`BaseSpring`);
    ``clamp="pyelastica"`` uses PyElastica's ``OneEndFixedBC`` (the first director fixed).
    ``stress`` is :class:`MuscleForcing`'s. ``integral``, a gain in 1/s, turns on the law's
    integral action (docs/MODEL.md §8).

    Returns the control steps' ``t`` (s), ``tip`` (m), ``activations`` and ``status``, the
    designs, and ``phase_end_tips``: the tip at the end of each phase (m)."""
    every = int(round(control_period / dt))
    if every < 1 or abs(every * dt - control_period) > 1e-9 * control_period:
        raise ValueError("`control_period` must be a whole number of `dt`")
    designs = [_design.reach(t, hill=hill, strength=strength, check=False) for t in targets]
    phases = [(i * phase_duration, d) for i, d in enumerate(designs)]
    rod = arm_rod(elements)
    sim = _Simulator()
    sim.append(rod)
    if clamp == "pyelastica":
        sim.constrain(rod).using(
            ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
        )
    elif clamp == "model":
        sim.constrain(rod).using(ea.GeneralConstraint, constrained_position_idx=(0,))
        sim.add_forcing_to(rod).using(BaseSpring)
    else:
        raise ValueError(f'`clamp` must be "model" or "pyelastica", got {clamp!r}')
    activations = Activations()
    sim.add_forcing_to(rod).using(
        MuscleForcing, activations=activations, hill=hill, strength=strength, stress=stress
    )
    sim.dampen(rod).using(
        ea.AnalyticalLinearDamper, uniform_damping_constant=damping, time_step=dt
    )
    record: Dict[str, List] = {}
    sim.collect_diagnostics(rod).using(
        ControlCallback,
        activations=activations,
        phases=phases,
        every=every,
        record=record,
        integral=integral,
        period=control_period,
        damping=damping,
    )
    sim.finalize()
    stepper = ea.PositionVerlet()
    steps = int(round(phase_duration / dt))
    time = np.float64(0.0)
    ends = []
    for _ in designs:
        for _ in range(steps):
            time = stepper.step(sim, time, dt)
        ends.append(rod.position_collection[:2, -1].copy())
    return {
        "t": np.array(record["t"]),
        "tip": np.array(record["tip"]),
        "activations": np.array(record["activations"]),
        "status": record["status"],
        "designs": designs,
        "phase_end_tips": np.array(ends),
    }
