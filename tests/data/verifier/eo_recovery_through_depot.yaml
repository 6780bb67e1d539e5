# plans: every-optimal finds a Lemma 1 violation in a choice of recovery path: of two shortest
# recovery paths, Algorithm 2's tie-break takes the one that stays out of sync; the other passes
# a depot, where the agent syncs early and gets a new plan that leaves before k*.
# The line o q r t S (site S), and off it p (next to q), y and z, with the edges p–y, p–z, y–t,
# z–t and z–S; the depots are t and z.
#  - τ^0 for U is o q r t S (o q p z S is as short; node order puts r before p): k*_U = 3.
#  - Envelope: one event, U at step 1 (intended q). Pushed onto p, U rejoins its plan at t at
#    step 3 by p y t or p z t (n* = 2 = k* − κ: the hypothesis holds).
#  - own: Algorithm 2 takes p y t (y comes before z in node order): U is on t at k* = 3, in
#    sync. Pushed ahead onto r it waits there (n* = 1); pushed back onto o it is unrecoverable
#    and lost (excluded by the hypothesis). sync holds.
#  - every-optimal: p z t puts U on the depot z at step 2: it syncs, and every optimal new plan
#    from z goes z → S (S at step 3 instead of 4), so U is on S at k* = 3: violated.
#  - assume: none: the push back onto o loses U off the depot: violated under both.
format: syncguard/1
name: eo-recovery-through-depot
horizon: 4
graph:
  nodes: {o: [0, 1], q: [1, 1], r: [2, 1], t: [3, 1], S: [4, 1], p: [1, 0], y: [2, 0], z: [3, 0]}
  edges: [[o, q], [q, r], [r, t], [t, S], [q, p], [p, y], [p, z], [y, t], [z, t], [z, S]]
  regions:
    depot: [t, z]
agents:
  U: {kind: uav, start: o}
sync:
  U: [{at: depot}]
tasks:
  - {id: east, at: [S]}
disturbances:
  envelope: {agents: [U], steps: [1, 1], radius: 1, max_events: 1}
check:
  - {property: sync, agent: U, expect: holds}
  - {property: sync, agent: U, plans: every-optimal, expect: violated}
  - {property: sync, agent: U, assume: none, expect: violated}
  - {property: sync, agent: U, assume: none, plans: every-optimal, expect: violated}
