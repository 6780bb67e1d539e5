# Regression test of a verifier bug the explicit checker found (fixed): an agent lost only in
# sub-step 6 still satisfied the site it stood on at that step.
#
# One always-in-sync UAV on n0 - n1 - n2, battery 3, move 1, wait 1; sites s0 (n1), s1 (n2); H = 3.
# Plan at 0: n0/3 n1/2 n2/1 then a last step to n1 or n2 with energy 0. Envelope: step 2 only,
# radius 0, energy_loss 1: the one event leaves U on n2 with 0 instead of 1.
# At step 2 U is off plan and unrecoverable (nothing is reachable from n2/0: every step costs 1),
# but in sync: it uploads s1 (it stands on n2: the executor records s1 satisfied and confirmed
# at step 2), then the planner finds no plan from n2/0 and U is lost in sub-step 6.
# docs/semantics.md: "an agent lost only in sub-step 6 did satisfy and upload at that step". So
# the realized trajectory visits s0 (1) and s1 (2):
#  - theorem2 (i_max = U, k* = 1, k' = 1: the disturbance at 2 is outside [0, 1]): holds;
#  - theorem2 / theorem1 with assume: none: holds (every run visits both sites);
#  - satisfaction from 1 with assume: none (k* = 2, k' = 2, X̂' = s1; U stands on n2 at 2): holds.
# (The verifier used to count an agent as lost at the step of any recorded loss, and so
# reported s1 unvisited / not satisfied.)
format: syncguard/1
name: late-loss-visit
horizon: 3
graph:
  nodes: {n0: [0, 0], n1: [1, 0], n2: [2, 0]}
  edges: [[n0, n1], [n1, n2]]
agents:
  U: {kind: uav, start: n0, energy: {capacity: 3, move_cost: 1, wait_cost: 1}}
tasks:
  - {id: s0, at: [n1]}
  - {id: s1, at: [n2]}
disturbances:
  envelope: {agents: [U], steps: [2, 2], radius: 0, energy_loss: 1, max_events: 1}
check:
  - {property: theorem2, expect: holds}
  - {property: theorem2, assume: none, expect: holds}
  - {property: theorem1, assume: none, expect: holds}
  - {property: satisfaction, agent: U, from: 1, assume: none, expect: holds}
