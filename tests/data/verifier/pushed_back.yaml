# An always-in-sync UAV on the line n0 - n1 - n2 - n3 - n4 must reach n4; H = 5, so the plan
# at step 0 is n0 n1 n2 n3 n4 and then n4 or n3 at step 5 (one spare step).
# Envelope: step 1 only, radius 1 around the intended n1: pushed to n0 or to n2.
#  - Pushed to n2 (ahead): eigen(2) = n2, wait: n* = 1.
#  - Pushed back to n0: eigen(2) = n2, eigen(3) = n3, eigen(4) = n4 are 2, 3, 4 hops away in 1,
#    2, 3 steps: no; eigen(5) (n4 or n3) is reachable in 4 steps: n* = 4.
# recoverability: max_steps 3 is violated (n* = 4), max_steps 4 holds; until_sync holds (U has
# no sync rule, so it need only be recoverable before H).
# theorem1: the undisturbed run reaches n4 at 4: holds. Without the hypothesis, the pushed-back
# U (in sync) gets a new plan from n0 at step 1 that still reaches n4 at 5: holds too.
format: syncguard/1
name: pushed-back
horizon: 5
graph:
  nodes: {n0: [0, 0], n1: [1, 0], n2: [2, 0], n3: [3, 0], n4: [4, 0]}
  edges: [[n0, n1], [n1, n2], [n2, n3], [n3, n4]]
agents:
  U: {kind: uav, start: n0}
tasks:
  - {id: far, at: [n4]}
disturbances:
  envelope: {agents: [U], steps: [1, 1], radius: 1, max_events: 1}
check:
  - {property: plan, expect: holds}
  - {property: theorem1, expect: holds}
  - {property: theorem1, assume: none, expect: holds}
  - {property: recoverability, max_steps: 3, expect: violated}
  - {property: recoverability, max_steps: 4, expect: holds}
  - {property: recoverability, until_sync: true, expect: holds}
