# Transform-diagonalised implicit viscosity and exact projection (plugins/fluid/fft.py).
name: fft
workers: 1      # scipy.fft threads; 1 is fastest on 2 cores below ~1e5 cells and in sweeps
