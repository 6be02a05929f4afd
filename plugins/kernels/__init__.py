"""Regularised delta kernels."""
