"""Closed-loop simulation through the generated functions."""
