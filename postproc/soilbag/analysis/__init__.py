"""Numbers from runs: a cyclic run against the formulas, per-cycle metrics, a prepared sample, accuracy."""
