# Chorin projection with ADI viscosity: Peaceman-Rachford in 2D, Douglas-Gunn in 3D
# (plugins/fluid/projection_adi.py).  Line solves factorised once per (grid, dt).
name: projection_adi
workers: null   # scipy.fft threads for the pressure Poisson solve; null = min(2, cores)
