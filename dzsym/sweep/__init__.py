"""Sweeps of a case's claimed properties over random dead zones and initial states."""
