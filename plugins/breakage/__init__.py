"""Breakage rules."""
