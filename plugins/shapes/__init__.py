"""Shapes that bodies fill."""
