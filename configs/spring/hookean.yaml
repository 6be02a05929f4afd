# Linear springs.  Give the network shear modulus G (Pa), or the paper's raw coefficient as
# k_over_d0 (Pa; the paper's Table 1 has k = 66.750 d0, i.e. k_over_d0=66.75), or k (kg/s^2).
name: hookean
G: 1.0
k_over_d0: null
k: null
