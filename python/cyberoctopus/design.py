"""The static design (docs/MODEL.md §4): activations α whose equilibrium brings the tip to a
target (:func:`reach`) or wraps the distal arm around a disc (:func:`grasp`), on the plant's
grid of :data:`cyberoctopus.ELEMENTS` elements, as ``harness design`` makes them."""

from ._native import Design, DesignError, DesignStatus
from ._native import grasp as grasp
from ._native import reach as reach

__all__ = ["Design", "DesignError", "DesignStatus", "grasp", "reach"]
