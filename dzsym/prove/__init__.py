"""Provers: region splitting, sympy sign reasoning, z3 and cvc5 (printers over one semantics table),
numeric falsification, verdicts (proved, refuted, unknown, vacuous, error)."""
