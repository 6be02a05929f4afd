# @package _global_
# shear_layer3d with a lattice as fine as the grid, the 3D rheometer's sample for stiff
# materials: d0 = (2 sqrt(2) / 3) h = 0.94 h makes the FCC cube edge (sqrt(2) d0 = 3.33 um)
# four thirds of a cell, so that the periodic widths (40 and 20 cells) and the layer's height
# (16 cells) hold whole lattice periods and the layer has no seam.  The coarser d0 = sqrt(2) h
# lattice of shear_layer3d lets the gap's flow seep into its top planes: in oscillation that
# reads as a loss growing with the stiffness (G'' 3.5 % of |G*| at 1 kPa; studies/rheology).
defaults:
  - shear_layer3d
  - _self_

scene:
  name: shear_layer3d_fine
  network:
    d0: 2.3570226039551585e-6   # 2 sqrt(2) h / 3
