"""The model: the bag's geometry, the paper's formulas, exact stiffness, calibrated constants."""
