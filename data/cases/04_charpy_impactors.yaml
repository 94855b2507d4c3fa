# The Charpy V-notch bar of 04_charpy_t4.yaml (same mesh, material, DEs and failure
# laws) loaded as in the machine: struck by a rigid striker edge of 2 mm radius carrying
# the pendulum's mass, and resting on two rigid anvil cylinders of 1 mm radius 40 mm apart,
# instead of a velocity imposed on a strip and y held on two strips. The bar is free to
# lift off the anvils and to slide on them (no friction); the contacts are the penalty of
# solver/model/impactor.hpp, their forces and motions in /history/series/impactor_*
# (docs/loads.md).
# Measured (`solver run data/cases/04_charpy_impactors.yaml -o out --threads 2`, 29 s):
# the striker's line contact on the 1.5 mm tetrahedra concentrates the strain under it,
# so the first elements are substituted there (3.9 us; at the notch tip only later),
# where the imposed strip substitutes the notch tip first (6 us). 128 events, 11,665 DEs,
# 3,217 broken beams (1,370 with the imposed strip), energy balance error 4.0e-3; one
# early event under the striker (597 DEs at 5.8 us, while the bar holds little energy)
# changes the total by -17.7 %, the largest jump of the run. Striker: up to 2.9e4 N, still
# at 5.48 m/s at 70 us; each anvil up to 9e3 N.
title: Charpy V-notch bar, T4 Gmsh mesh, struck by a rigid striker on rigid anvils
mesh:
  source: file
  file: ../meshes/charpy_t4.msh
material:
  young: 190e9
  poisson: 0.3
  density: 8000
time:
  end_time: 7e-5
  safety: 0.5
de:
  radius_mean: 0.2e-3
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
impactors:
  - name: striker             # the ISO 148-1 2 mm striker edge, the pendulum's mass
    shape: cylinder
    position: [0.0275, 0.01201, 0.005]
    axis: [0, 0, 1]
    radius: 0.002
    mass: 19.8                # 300 J at 5.5 m/s
    velocity: [0, -5.5, 0]
  - name: anvil_left          # the anvils' 1 mm radii, 40 mm apart, held still
    shape: cylinder
    position: [0.0075, -0.00101, 0.005]
    axis: [0, 0, 1]
    radius: 0.001
    motion: imposed
  - name: anvil_right
    shape: cylinder
    position: [0.0475, -0.00101, 0.005]
    axis: [0, 0, 1]
    radius: 0.001
    motion: imposed
output:
  frames: 35
