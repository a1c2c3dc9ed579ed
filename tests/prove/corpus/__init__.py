"""Textbook derivations from outside the two papers, each with its true claim and mutants."""
