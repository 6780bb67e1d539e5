# A UAV starts on the depot n1 of the line n0-n1-n2-n3 and must visit both ends within H = 4.
# The only plan that does it is n1 n0 n1 n2 n3 (the other order needs 1+3+... = 5 moves), so the
# plan at step 0 puts U at the depot at step 2: k*_U = 2, and on site west at step 1: k'_U = 1,
# X̂' = west. The envelope has exactly one event: at step 1 U (intended n0) is pushed onto n1.
#  - Pushed onto the depot at step 1, U is in sync and the planner is asked again, from n1 at
#    step 1 with {west, east}: 3 steps cannot reach both ends, so there is no plan; U keeps its
#    eigen plan and recovers by waiting on n1 (n* = 1: eigen(2) = n1). It is at the depot at
#    k* = 2 (sync holds), then goes n2 n3: east is visited, west never.
#  - satisfaction: the push at κ = 1 needs n* = 1 > k' − κ = 0, so the hypothesis excludes that
#    run; the undisturbed run stands on west at step 1: holds. Without the hypothesis the pushed
#    run is at n1, not on west, at k' = 1: violated.
#  - theorem2: i_max = U (the only agent), condition 3 (n* = 1 > k'_max − κ = 0) excludes the
#    pushed run, the undisturbed run visits west (1) and east (4): holds; with assume: none the
#    pushed run never visits west: violated.
#  - recoverability: the one disturbance has n* = 1: within max_steps 1 and within the steps to
#    U's next sync in τ^0 (step 2, bound 1).
format: syncguard/1
name: depot-left
horizon: 4
graph:
  nodes: {n0: [0, 0], n1: [1, 0], n2: [2, 0], n3: [3, 0]}
  edges: [[n0, n1], [n1, n2], [n2, n3]]
  regions:
    depot: [n1]
agents:
  U: {kind: uav, start: n1}
sync:
  U: [{at: depot}]
tasks:
  - {id: west, at: [n0]}
  - {id: east, at: [n3]}
planner: {algorithm: alg3, objective: makespan}
disturbances:
  envelope: {agents: [U], steps: [1, 1], radius: 1, energy_loss: 0, max_events: 1}
check:
  - {property: plan, expect: holds}
  - {property: theorem1, expect: holds}
  - {property: sync, agent: U, expect: holds}
  - {property: sync, agent: U, assume: none, expect: holds}
  - {property: satisfaction, agent: U, expect: holds}
  - {property: satisfaction, agent: U, assume: none, expect: violated}
  - {property: theorem2, expect: holds}
  - {property: theorem2, assume: none, expect: violated}
  - {property: recoverability, max_steps: 1, expect: holds}
  - {property: recoverability, until_sync: true, expect: holds}
