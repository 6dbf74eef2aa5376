"""Contact states of a roller against its slot, as stored per sample (``<roller>.contact_state``).

The codes are floats in the stored signals so that they share the diagnostics' arrays:

* ``0`` rolling: on the outer edge, slip below the friction law's transition velocity;
* ``1`` sliding: on the outer edge, slipping;
* ``2`` lifted: off the outer edge (in free flight across the clearance, or on the inner edge);
* ``3`` impact: in contact with an end cap.
"""
from __future__ import annotations

CONTACT_STATES: dict[int, str] = {0: "rolling", 1: "sliding", 2: "lifted", 3: "impact"}
"""Code -> name of a roller's contact state."""

ROLLING, SLIDING, LIFTED, IMPACT = 0, 1, 2, 3
