# A UAV U must reach the east end of a line n0..n6 (x = 0..6 m). The base B never leaves n0
# and has no sync rule (always in sync: grounded); the relay R never leaves n2 and is 2 m from
# B. U is in sync through at most one relay, every link within 2 m: directly with B on n0..n2,
# through R on n0..n4. U starts on n3, out of B's direct range but in R's. Expected verdicts:
# see tests/test_relay_sync.py::test_verify_line_relay.
format: syncguard/1
name: relay-line
horizon: 5
graph:
  nodes: {n0: [0, 0], n1: [1, 0], n2: [2, 0], n3: [3, 0], n4: [4, 0], n5: [5, 0], n6: [6, 0]}
  edges: [[n0, n1], [n1, n2], [n2, n3], [n3, n4], [n4, n5], [n5, n6]]
  regions:
    base: [n0]
    mid: [n2]
agents:
  B: {kind: base, start: n0, nodes: base}
  R: {kind: relay, start: n2, nodes: mid}
  U: {kind: uav, start: n3}
sync:
  R: [{within: 2, of: B}]
  U: [{relay: {within: 2}, max_relays: 1}]
tasks:
  - {id: east, at: [n6], kinds: [uav]}
planner: {algorithm: alg3, objective: makespan}
disturbances:
  envelope: {agents: [U], steps: [1, 3], radius: 1, energy_loss: 0, max_events: 1}
check:
  - {property: plan, expect: holds}
  - {property: theorem1, expect: holds}
  - {property: sync, agent: U, expect: holds}
  - {property: sync, agent: U, assume: none, expect: violated}
