"""Provers: region splitting, sympy sign reasoning, z3, numeric falsification, verdicts."""
