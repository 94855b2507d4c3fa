# The Kalthoff-Winkler plate of 03_kalthoff_16p5.yaml struck by a projectile instead of an
# imposed edge velocity: a rigid steel cylinder 50 mm in diameter and 50 mm long (the half
# model carries half of it, 0.393 kg) hits the edge x = 0 at 16.5 m/s over y < 25 mm. Being
# rigid, its face moves the edge at its own velocity (an elastic projectile of the same
# steel would give about half its speed, so the experiment's 33 m/s), and the plate slows
# it: measured, 16.5 to 10.9 m/s by 20 us and to 1.4 m/s by 90 us. So this light
# projectile loads the notch tip for a much shorter time than the imposed edge velocity
# does: 235 broken beams at 90 us against 2,398, and no crack at ~70 degrees (docs/loads.md).
# The contact is the penalty of solver/model/impactor.hpp; force and motion are in
# /history/series/impactor_projectile.
title: Kalthoff-Winkler half plate struck by a 50 mm steel cylinder at 33 m/s
mesh:
  source: kalthoff
  kalthoff:
    element_size: 0.005
    notch_element_size: 0.0025
    layers: 2
material:
  young: 190e9
  poisson: 0.3
  density: 8000
time:
  end_time: 9e-5
  safety: 0.5
de:
  radius_mean: 0.5e-3
  radius_spread: 0.25
  seed: 1
  calibration_cache: ../calibrations.h5
  failure: axial_strain
  failure_threshold: 4e-3
remesh:
  enabled: true
  criterion: max_principal_strain
  threshold: 3e-3
  check_every: 5
  coalescence: extend
boundary_conditions:
  - name: symmetry
    kind: symmetry
    axis: 1
    select: plane
    point: [0, 0, 0]
    normal: [0, 1, 0]
impactors:
  - name: projectile
    shape: cylinder
    position: [-0.02501, 0, 0.0045]  # its front face 10 um off the edge x = 0
    axis: [1, 0, 0]
    radius: 0.025
    length: 0.05
    mass: 0.3927                     # half of 8000 kg/m3 x pi x 0.025^2 x 0.05
    velocity: [16.5, 0, 0]
output:
  frames: 30
