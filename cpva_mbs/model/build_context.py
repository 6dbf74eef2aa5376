"""What a rotor is built with besides the tree: :class:`BuildContext`.

It sits in the model layer, below the rotors, so that the model (:meth:`cpva_mbs.Model.build_tree`)
can make one; the rotors' interface (:mod:`cpva_mbs.components.rotors.base`) re-exports it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only
    from cpva_mbs.model.run_up import RunUp


@dataclass(frozen=True)
class BuildContext:
    """The model's parts a rotor's :meth:`~cpva_mbs.components.rotors.base.Rotor.build` may use; a rotor
    ignores what it does not use.

    Attributes
    ----------
    run_up : RunUp or None
        The model's run-up (:class:`cpva_mbs.model.RunUp`), or None. A rotor whose own governor
        drives it (``governs_run_up``) builds it into its tree; the others leave it to the
        model's coupling.
    carried_inertia : float
        The absorbers' locked inertia on the rotor's carrier, kg m^2 (0 without absorbers or
        without a run-up): part of a run-up's inertia torque.
    """

    run_up: "RunUp | None" = None
    carried_inertia: float = 0.0
