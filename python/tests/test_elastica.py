"""This arm's muscles and controller on PyElastica's rod (`cyberoctopus.elastica`)."""

import numpy as np
import pytest

import cyberoctopus as co

ea = pytest.importorskip("elastica", reason="PyElastica is not installed")
from cyberoctopus import elastica  # noqa: E402


def test_a_pyelastica_arm_reads_as_this_projects_state():
    rod = elastica.arm_rod(100)
    s, ours = elastica.state_of(rod), co.Rod().state
    # Node positions from two constructions of the same straight arm: equal to round-off.
    assert np.allclose(s.positions, ours.positions, rtol=0, atol=1e-16)
    assert np.array_equal(s.thetas, ours.thetas) and not s.omegas.any()
    # PyElastica's mass at a free node is this plant's lumped ρAΔs/2 per element touched.
    masses = rod.mass[1:]
    assert masses[-1] < masses[0]


@pytest.mark.parametrize("stress", ["internal", "applied"])
def test_the_muscles_are_internal_loads(stress):
    # Internal loads sum to nothing: the forces on all nodes, base included, and the
    # moment about the base of forces and couples together.
    rod = elastica.arm_rod(100)
    rod.position_collection[1, 1:] = 0.02 * np.sin(np.linspace(0, 2, 100))  # a bent arm
    d3 = np.diff(rod.position_collection, axis=1)
    d3 /= np.linalg.norm(d3, axis=0)
    rod.director_collection[2] = d3
    rod.director_collection[1] = np.array([[0.0], [0.0], [1.0]])
    rod.director_collection[0] = np.cross(rod.director_collection[1].T, d3.T).T
    # Top and bottom unequal, so that the muscles bend as well as pull.
    u = np.array([0.7] * 4 + [0.1] * 4 + [0.5] * 4)
    forcing = elastica.MuscleForcing(elastica.Activations(u.copy()), hill=False, stress=stress)
    rod.external_forces[:] = 0.0
    rod.external_torques[:] = 0.0
    forcing.apply_forces(rod)
    forcing.apply_torques(rod)
    f = rod.external_forces[:2]
    scale = np.abs(f).max()
    assert scale > 1e-3  # N: the muscles pull
    # Sums of 200 terms of up to 1e-3 N: round-off (measured 1.0e-17 and 2.8e-18 N).
    assert np.abs(f.sum(axis=1)).max() < 1e-16
    # The moment about the base: the couples telescope and each element's lever term
    # cancels its pair of forces' moment, leaving −m_0, the couple at the clamp, whose
    # counterpart acts on the base frame, outside the rod.
    x = rod.position_collection[:2]
    moment = (x[0] * f[1] - x[1] * f[0]).sum() + rod.external_torques[1].sum()
    muscles = co.Rod(hill=False)
    muscles.set_state(elastica.state_of(rod))
    muscles.set_activations(u)
    _, couple = muscles.muscle_stress()
    # N·m: the couples and lever terms summed are not zeros (their largest measured 1.6e-4).
    assert np.abs(rod.external_torques[1]).max() > 1e-5
    # Round-off of sums of 300 terms of up to 1e-4 N·m (measured 1.2e-19 and 8e-20).
    assert abs(moment + couple[0]) < 1e-18


def test_the_controller_drives_pyelastica_as_it_drives_this_plant():
    # 0.3 s of the first target: PyElastica's tip against this plant's.
    out = elastica.run_reach(((0.10, 0.12),), phase_duration=0.3)
    series, _ = co.run({"duration": 0.3, "phases": [{"start": 0.0, "reach": [0.10, 0.12]}]})
    assert len(out["t"]) == 301 and set(out["status"]) == {"converged"}
    assert out["activations"].min() >= 0.0 and out["activations"].max() <= 1.0
    gap = np.linalg.norm(out["tip"][:300] - series["tip"], axis=1)
    # Measured: at most 1.2 mm (at 0.14 s) while the tips move 78 mm: the two rods'
    # discretisations differ (docs/PYTHON.md).
    assert gap.max() < 2e-3
    assert np.linalg.norm(out["tip"][-1] - [0.10, 0.12]) < np.linalg.norm(out["tip"][0] - [0.10, 0.12])
