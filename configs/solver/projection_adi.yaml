# Chorin projection with ADI viscosity: Peaceman-Rachford in 2D, Douglas-Gunn in 3D
# (plugins/fluid/projection_adi.py).  Line solves factorised once per (grid, dt).
name: projection_adi
workers: 1      # scipy.fft threads; 1 is fastest on 2 cores below ~1e5 cells and in sweeps
