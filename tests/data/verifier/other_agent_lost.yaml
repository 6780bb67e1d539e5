# Theorem 2's conditions 2–3 speak only of i_max; another agent's disturbance can still leave a
# site of Ξ_0 unvisited. U1 lives on a0 - a1 - a2 (depot a1, start a1), U2 on b0 - b1 (no sync
# rule: always in sync) with a battery of 1 quantum; the bridge a2 - b0 is in neither's nodes.
# Sites: wa (a0), ea (a2) for U1, sb (b1) only U2 can reach. H = 3.
# Plan at 0: U1 a1 a0 a1 a2 (or the mirror a1 a2 a1 a0), U2 b0 b1 b1 b1 (energy 1 0 0 0).
#   k*_U1 = 2, k'_U1 = 1 (a0, or a2 in the mirror); k*_U2 = 1, k'_U2 = 1 (b1). Tie: i_max = U1
#   (listed first), k'_max = 1.
# Envelope: U2 at step 1 only, radius 0, energy_loss 1: the only event drains U2 (0 − 1 < 0), so
# it is lost at step 1 on b1 and never satisfies sb. U1 has no disturbance, so conditions 1–3
# hold in that run, and sb is never visited: theorem2 is violated under its hypothesis.
# theorem1 (no disturbances) holds; sync of U1 holds (U1 is never disturbed; the planner's
# replans keep it on a1 at step 2: from step 1 its only way to visit the other end is via a1).
format: syncguard/1
name: other-agent-lost
horizon: 3
graph:
  nodes: {a0: [0, 0], a1: [1, 0], a2: [2, 0], b0: [3, 0], b1: [4, 0]}
  edges: [[a0, a1], [a1, a2], [a2, b0], [b0, b1]]
  regions:
    left: [a0, a1, a2]
    right: [b0, b1]
    depot: [a1]
agents:
  U1: {kind: uav, start: a1, nodes: left}
  U2: {kind: uav, start: b0, nodes: right, energy: {capacity: 1, move_cost: 1, wait_cost: 0}}
sync:
  U1: [{at: depot}]
tasks:
  - {id: wa, at: [a0]}
  - {id: ea, at: [a2]}
  - {id: sb, at: [b1]}
disturbances:
  envelope: {agents: [U2], steps: [1, 1], radius: 0, energy_loss: 1, max_events: 1}
check:
  - {property: plan, expect: holds}
  - {property: theorem1, expect: holds}
  - {property: theorem2, expect: violated}
  - {property: sync, agent: U1, expect: holds}
  - {property: recoverability, max_steps: 3, expect: violated}
