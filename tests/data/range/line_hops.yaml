# A UAV U must visit both ends of a line n0..n4; it is in sync only within one hop of the ground
# station G, which never leaves n2 (so U syncs on n1, n2 and n3). Expected verdicts: see
# tests/test_range_sync.py::test_verify_line_hops.
format: syncguard/1
name: range-line-hops
horizon: 6
graph:
  nodes: {n0: [0, 0], n1: [1, 0], n2: [2, 0], n3: [3, 0], n4: [4, 0]}
  edges: [[n0, n1], [n1, n2], [n2, n3], [n3, n4]]
  regions:
    mid: [n2]
agents:
  G: {kind: station, start: n2, nodes: mid}
  U: {kind: uav, start: n2}
sync:
  U: [{within_hops: 1, of: G}]
tasks:
  - {id: west, at: [n0], kinds: [uav]}
  - {id: east, at: [n4], kinds: [uav]}
planner: {algorithm: alg3, objective: makespan}
disturbances:
  envelope: {agents: [U], steps: [1, 3], radius: 1, energy_loss: 0, max_events: 1}
check:
  - {property: plan, expect: holds}
  - {property: theorem1, expect: holds}
  - {property: sync, agent: U, expect: holds}
  - {property: sync, agent: U, assume: none, expect: violated}
