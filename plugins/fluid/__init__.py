"""Fluid solvers."""
