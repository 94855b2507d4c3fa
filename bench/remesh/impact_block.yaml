# A 40 x 20 x 9 mm steel block struck at 10 m/s on x = 0: the compressive front crosses it
# in 8 us. With remeshing on (equivalent strain above 1.2e-3), about 50 extension events
# follow the front; bench/remesh/event_noise.sh compares the DEs' non-affine velocity
# noise after them with the same block fully DEM and after one event alone.
title: impact block, extension events behind a compressive front
mesh:
  source: box
  lo: [0, 0, 0]
  hi: [0.04, 0.02, 0.009]
  cells: [16, 8, 2]
material:
  young: 190e9
  poisson: 0.3
  density: 8000
time:
  end_time: 8e-6
  safety: 0.5
de:
  radius_mean: 0.5e-3
  radius_spread: 0.25
  seed: 1
  calibration_cache: ../../data/calibrations.h5
remesh:
  enabled: true
  criterion: equivalent_strain
  threshold: 1.2e-3
  check_every: 5
boundary_conditions:
  - name: impact
    kind: velocity
    select: plane
    point: [0, 0, 0]
    normal: [1, 0, 0]
    components: [x]
    function: constant
    value: 10
output:
  frames: 40
