"""Magnet elastic element (SPEC section 2): geometry, pair forces, slice model, 3-D check.

- :mod:`.geometry`: eqs 1-3, fit and overlap checks (:class:`ElementGeometry`);
- :mod:`.force`: pair force ``F(d)`` from physics (closed form), a vendor table, scaling, cache;
- :mod:`.slice_model`: eqs 4-6, the element as a :class:`~nsea_control.profile.Profile`;
- :mod:`.field3d`: the whole element in 3-D with magpylib fields, for verification;
- :mod:`.design_space`: the N, alpha_max and R2 studies.
"""

from .force import (
    ForceCurve,
    arc_pair_force,
    box_pair_force,
    cache_dir,
    element_force_curve,
    physics_force_curve,
    vendor_force_curve,
)
from .geometry import (
    GRADES,
    ElementGeometry,
    best_box_length,
    beta_max,
    beta_total,
    box_max_thickness,
    element_geometry,
)
from .slice_model import (
    ARC_COEFFICIENT,
    K_MAX_MARGIN,
    ElementMetrics,
    ElementProfile,
    contact_deflection,
    element_metrics,
    element_profile,
    gap_offset_profiles,
    slice_torque,
)

__all__ = [
    "ARC_COEFFICIENT",
    "GRADES",
    "K_MAX_MARGIN",
    "ElementGeometry",
    "ElementMetrics",
    "ElementProfile",
    "ForceCurve",
    "arc_pair_force",
    "best_box_length",
    "beta_max",
    "beta_total",
    "box_max_thickness",
    "box_pair_force",
    "cache_dir",
    "contact_deflection",
    "element_force_curve",
    "element_geometry",
    "element_metrics",
    "element_profile",
    "gap_offset_profiles",
    "physics_force_curve",
    "slice_torque",
    "vendor_force_curve",
]
