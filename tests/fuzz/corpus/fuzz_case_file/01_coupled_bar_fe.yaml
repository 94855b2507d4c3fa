# The paper's coupling test (sec. 6.1, Figures 14-18): a steel bar 0.06 m long with a
# 0.01 x 0.01 m section along z, clamped at z = 0, pulled at z = 0.06 by a sinusoidal
# end displacement. Half DE (z < 0.03, packed and calibrated at the start), half FE,
# coupled at z = 0.03. Compare with 01_coupled_bar_fe.yaml and 01_coupled_bar_de.yaml.
#
# End displacement u_z(t) = A (1 - cos(2 pi t / T)) / 2 with A = 6e-6 m (a mean strain
# of 1e-4, 20 MPa: elastic and far from any failure) and T = 1e-4 s, about eight times
# the time a wave takes to cross the bar (L / c = 12 us). The paper does not give the
# values of its Figure 16; this choice starts at rest with zero velocity (no shock),
# loads slowly enough that the reaction follows the stiffness, yet keeps visible waves.
title: coupled bar, FE only (paper sec. 6.1 reference), reduced size for CTest
mesh:
  source: box
  lo: [0, 0, 0]
  hi: [0.01, 0.01, 0.06]
  cells: [5, 5, 28]        # reduced: 700 H8
material:
  young: 200e9
  poisson: 0.3
  density: 8000
time:
  end_time: 1e-4
  safety: 0.5
boundary_conditions:
  - name: clamp
    kind: fixed
    select: plane
    point: [0, 0, 0]
    normal: [0, 0, 1]
  - name: pull
    kind: displacement
    select: plane
    point: [0, 0, 0.06]
    normal: [0, 0, 1]
    components: [z]
    function: sinusoid
    amplitude: 3e-6
    offset: 3e-6
    period: 1e-4
    phase: -1.5707963267948966
output:
  frames: 4
