# A UAV U (start n1) must reach n4; it is in sync within 2 m of the ground vehicle G, which
# never leaves n0 (x = 0): on n0, n1 or n2. Expected verdicts: see
# tests/test_range_sync.py::test_verify_metres_scenario.
format: syncguard/1
name: range-line
horizon: 6
graph:
  nodes: {n0: [0, 0], n1: [1, 0], n2: [2, 0], n3: [3, 0], n4: [4, 0]}
  edges: [[n0, n1], [n1, n2], [n2, n3], [n3, n4]]
  regions:
    base: [n0]
agents:
  G: {kind: ugv, start: n0, nodes: base}
  U: {kind: uav, start: n1}
sync:
  U: [{within: 2, of: G}]
tasks:
  - {id: far, at: [n4]}
planner: {algorithm: alg3, objective: makespan}
disturbances:
  envelope: {agents: [U], steps: [1, 3], radius: 1, energy_loss: 0, max_events: 1}
check:
  - {property: plan, expect: holds}
  - {property: theorem1, expect: holds}
  - {property: sync, agent: U, expect: holds}
