"""Evaluation of quadfmu tracking runs: the DESIGN §7 metrics, runners for several FMI
masters, and the comparison report against the seed paper's Table 3."""
