"""Type stubs of the extension module ``cyberoctopus._native`` (SI units throughout)."""

from os import PathLike
from typing import ClassVar, List, Optional, Tuple, Union, final

import numpy as np
import numpy.typing as npt

_ArrayLike = npt.ArrayLike
_F64 = npt.NDArray[np.float64]

ELEMENTS: int
"""Elements of the plant's default grid, the design's and the controller's (100)."""
MUSCLES: int
"""Muscles: LMt×4, LMb×4, TM×4, centred at 0.2…0.8 L0 (12)."""

class PlantError(RuntimeError):
    """The plant refused a setting or state, or its simulation blew up."""

class DesignError(RuntimeError):
    """A static design ended without converging; the message names its status."""

class ScenarioError(ValueError):
    """A scenario was malformed, had unknown keys or an out-of-range value."""

class RunError(RuntimeError):
    """A closed-loop run failed (a plant blow-up, a lost estimate, …)."""

@final
class DesignStatus:
    """How a static design's optimisation ended (compare with ``is`` or ``==``)."""

    CONVERGED: ClassVar["DesignStatus"]
    ITERATION_CAP: ClassVar["DesignStatus"]
    NO_DECREASE: ClassVar["DesignStatus"]
    NON_FINITE: ClassVar["DesignStatus"]
    INFEASIBLE: ClassVar["DesignStatus"]
    @property
    def label(self) -> str:
        """The name ``harness design`` prints (``converged``, ``iteration-cap``, …)."""
    @property
    def converged(self) -> bool: ...

@final
class QpStatus:
    """How the law's box QP ended a control step."""

    CONVERGED: ClassVar["QpStatus"]
    ITERATION_CAP: ClassVar["QpStatus"]
    NON_FINITE_INPUT: ClassVar["QpStatus"]
    @property
    def label(self) -> str:
        """The name ``timeseries.csv`` prints (``converged``, …)."""

@final
class State:
    """An arm's state on the plant's index spaces: the n free nodes (node 1…n) and the n
    elements."""

    def __new__(
        cls,
        positions: _ArrayLike,
        velocities: _ArrayLike,
        thetas: _ArrayLike,
        omegas: _ArrayLike,
    ) -> "State":
        """``positions`` (m) and ``velocities`` (m/s) of shape (n, 2); ``thetas`` (rad,
        counter-clockwise from lab x) and ``omegas`` (rad/s) of shape (n,); all finite.
        A wrong shape, dtype or a NaN raises ValueError naming the argument."""
    @property
    def elements(self) -> int: ...
    @property
    def positions(self) -> _F64:
        """Free-node positions, m, (n, 2), a copy."""
    @property
    def velocities(self) -> _F64:
        """Free-node velocities, m/s, (n, 2), a copy."""
    @property
    def thetas(self) -> _F64:
        """Element angles, rad, (n,), a copy."""
    @property
    def omegas(self) -> _F64:
        """Element angular velocities, rad/s, (n,), a copy."""
    @property
    def tip(self) -> _F64:
        """The last free node, m, (2,)."""

@final
class Rod:
    """The plant: a planar Cosserat rod with twelve muscles, straight at rest along +x at
    construction. Defaults are ``plant simulate``'s."""

    def __new__(
        cls,
        *,
        elements: int = 100,
        dt: float = 1e-5,
        hill: bool = True,
        strength: float = 1.0,
        damping: float = 8.0,
        damping_form: str = "uniform",
        tip_force: Optional[_ArrayLike] = None,
        disc: Optional[_ArrayLike] = None,
    ) -> "Rod":
        """``dt`` in s; ``strength`` scales both groups' n_max; ``damping`` is the decay rate
        γ in 1/s (``damping_form="uniform"``) or the per-length coefficient
        (``"per_length"``); ``tip_force`` (fx, fy) in N; ``disc`` (x, y, r) in m."""
    def step(self, n: int = 1) -> None:
        """Advances n time steps of ``dt``; a blow-up raises PlantError."""
    def set_activations(self, u: _ArrayLike) -> None:
        """The twelve activations in [0, 1], held until the next call."""
    @property
    def activations(self) -> _F64: ...
    @property
    def state(self) -> State:
        """The state, a copy."""
    def set_state(self, state: State) -> None:
        """Replaces the state (same number of elements)."""
    @property
    def positions(self) -> _F64:
        """Free-node positions, m, (n, 2): a read-only view of the rod's memory, no copy,
        that follows the rod as it steps (``state`` is a copy; ``set_state`` writes)."""
    @property
    def velocities(self) -> _F64:
        """Free-node velocities, m/s, (n, 2): a read-only live view."""
    @property
    def thetas(self) -> _F64:
        """Element angles, rad, (n,): a read-only live view."""
    @property
    def omegas(self) -> _F64:
        """Element angular velocities, rad/s, (n,): a read-only live view."""
    @property
    def tip(self) -> _F64:
        """The tip, m, (2,)."""
    @property
    def time(self) -> float:
        """Simulated time, s."""
    @property
    def elements(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def stable_dt(self) -> float:
        """The plant's estimate of its largest stable time step, s."""
    def energy(self) -> Tuple[float, float]:
        """(kinetic, elastic) energy, J."""
    def muscle_stress(self) -> Tuple[_F64, _F64]:
        """The muscles' stress at the current state and activations, without the elastic
        one: (tension along each element's director in N, couple at each Voronoi point in
        N·m; point 0 is the clamp), each of shape (n,)."""
    @property
    def max_penetration(self) -> float:
        """The deepest penetration of the disc so far, m."""

@final
class Design:
    """A static design on the plant's grid of ELEMENTS elements."""

    @property
    def alpha(self) -> _F64:
        """The activations α, (12,), in [0, 1]."""
    @property
    def tip(self) -> _F64:
        """The designed tip, m, (2,)."""
    @property
    def tip_distance(self) -> float:
        """Reach: to the target; grasp: to the disc's boundary; m."""
    @property
    def min_clearance(self) -> Optional[float]:
        """Grasp: the smallest clearance from the disc, m; reach: None."""
    @property
    def reached(self) -> Optional[bool]:
        """Reach: whether the designed tip is within 1 mm of the target; grasp: None."""
    @property
    def cost(self) -> float:
        """J at α, J."""
    @property
    def status(self) -> DesignStatus: ...
    @property
    def converged(self) -> bool: ...
    @property
    def matching_converged(self) -> bool: ...
    @property
    def iterations(self) -> int: ...
    @property
    def evaluations(self) -> int: ...
    @property
    def nu(self) -> _F64:
        """Desired (ν1, ν2) per element, (N, 2)."""
    @property
    def kappa(self) -> _F64:
        """Desired curvature per Voronoi point, 1/m, (N,)."""
    @property
    def shape(self) -> State:
        """The designed shape at rest."""

def reach(
    target: _ArrayLike,
    *,
    hill: bool = True,
    strength: float = 1.0,
    starts: int = 4,
    check: bool = True,
) -> Design:
    """The design that brings the tip to ``target`` (x, y) in m. Raises DesignError unless it
    converged or ``check`` is false."""

def grasp(
    centre: _ArrayLike,
    radius: float,
    *,
    hill: bool = True,
    strength: float = 1.0,
    starts: int = 4,
    check: bool = True,
) -> Design:
    """The design that wraps the distal arm around the disc of ``centre`` (m) and ``radius``
    (m). Raises DesignError unless it converged or ``check`` is false."""

@final
class Step:
    """One control step's answer."""

    @property
    def activations(self) -> _F64:
        """(12,), finite, in [0, 1]."""
    @property
    def error_norm(self) -> float:
        """‖e(u)‖, N/√m."""
    @property
    def status(self) -> QpStatus: ...
    @property
    def iterations(self) -> int: ...

@final
class Controller:
    """The energy-shaping law holding a design's strains, on ELEMENTS elements."""

    def __new__(
        cls,
        design: Design,
        *,
        couple_weight: float = 1e4,
        integral: Optional[float] = None,
        period: float = 1e-3,
        damping: float = 8.0,
    ) -> "Controller":
        """``couple_weight`` is w_θ, 1/m². ``integral``, a gain K in 1/s, turns on the
        integral action (a momentum observer whose estimate the law cancels), for steps
        ``period`` s apart on a model damped at ``damping`` 1/s."""
    @property
    def integral(self) -> Optional[Tuple[float, int]]:
        """The observer's estimate now, its largest entry (N or N·m), and its restarts;
        None with it off."""
    def set_design(self, design: Design) -> None:
        """Holds another design's strains from now on."""
    def step(self, state: State) -> Step:
        """The activations for ``state`` (ELEMENTS elements)."""

def arm_parameters() -> List[Tuple[str, float]]:
    """Table I's geometry and material: rest_length, base_radius, tip_radius (m),
    youngs_modulus, shear_modulus (Pa), density (kg/m³)."""

def run_file(path: Union[str, PathLike[str]]) -> Tuple[dict, str]: ...
def run_json(text: str) -> Tuple[dict, str]: ...

