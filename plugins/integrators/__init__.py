"""Time integrators: the order of the phases of a step."""
