# Lemma 1 read literally fails under its own hypothesis (docs/design.md §5: "in sync at k*_i" is read at
# exactly k*_i). Line w - d - e1 - e2, depot d, U starts on d, sites at w and e2, H = 5.
# The makespan-optimal plan at step 0 is d w d e1 e2 (all visited by 4; the other order needs
# 5 moves to e2 and back to w = step 5... d e1 e2 e1 d w visits w only at 5), so k*_U = 2.
# Envelope: one event, U at step 1 (intended w) pushed onto d.
#  - The push is 1-step recoverable (eigen(2) = d: wait), and 1 = k* − κ: the hypothesis holds.
#  - But on d at step 1 U is in sync, and the planner now finds d w d e1 e2 from step 1 (4 moves
#    in the 4 remaining steps; Alg. 3 adds no Φ/Ψ for an agent in sync), which U receives: at
#    k* = 2 it is on w, not on the depot. sync is violated, with and without the hypothesis.
#  - theorem2: k'_U = 1 (w), condition 3 excludes the pushed run (n* = 1 > 0); the undisturbed
#    run visits both: holds. Without the hypothesis the pushed run visits w (2) and e2 (5): holds.
format: syncguard/1
name: early-depot
horizon: 5
graph:
  nodes: {w: [0, 0], d: [1, 0], e1: [2, 0], e2: [3, 0]}
  edges: [[w, d], [d, e1], [e1, e2]]
  regions:
    depot: [d]
agents:
  U: {kind: uav, start: d}
sync:
  U: [{at: depot}]
tasks:
  - {id: west, at: [w]}
  - {id: east, at: [e2]}
disturbances:
  envelope: {agents: [U], steps: [1, 1], radius: 1, max_events: 1}
check:
  - {property: plan, expect: holds}
  - {property: sync, agent: U, expect: violated}
  - {property: sync, agent: U, assume: none, expect: violated}
  - {property: theorem2, expect: holds}
  - {property: theorem2, assume: none, expect: holds}
