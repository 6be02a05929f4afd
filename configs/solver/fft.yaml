# Transform-diagonalised implicit viscosity and exact projection (plugins/fluid/fft.py).
name: fft
workers: null   # scipy.fft threads; null = min(2, cores)
