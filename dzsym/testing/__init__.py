"""Reusable hypothesis strategies and property helpers for dead-zone control laws."""
