title: "box with overrides"
mesh: {source: box, lo: [0, 0, 0], hi: [0.2, 0.1, 0.1], cells: [4, 2, 2], element: T4}
material: &steel {young: 2.0e11, poisson: 0.3, density: 7800}
time: {end_time: 1e-5, safety: 0.5}
boundary_conditions:
  - {name: left, kind: fixed, select: plane, point: [0, 0, 0], normal: [1, 0, 0]}
  - name: right
    kind: velocity
    select: box
    box_lo: [0.2, 0, 0]
    box_hi: [0.2, 0.1, 0.1]
    components: [x]
    function: table
    times: [0, 1e-5]
    values: [0, 1.0]
probes: []
output: {frames: 2}
