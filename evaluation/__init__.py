"""Evaluation of quadfmu tracking runs: the tracking metrics of docs/conventions.md, runners for several FMI
masters, and the comparison report against the seed paper's Table 3."""
