# depot_left.yaml with a dead-end spur p off n0: the push at step 1 may now also land on p.
# Plan at step 0 (unique, as in depot_left): n1 n0 n1 n2 n3; k*_U = 2.
#  - Pushed onto p at step 1, U cannot rejoin its eigen plan (n1 at 2: p is 2 hops away; n2 at
#    3: 3 hops; n3 at 4: 4 hops): unrecoverable, and p is not the depot, so U is lost. It is not
#    in sync at k* = 2: with assume: none, sync is violated.
#  - With the hypothesis that run is excluded (no n* at all); the push onto n1 is recoverable in
#    1 = k* − κ and U waits on the depot at step 2 (as in depot_left): sync holds.
#  - recoverability until_sync: the push onto p is unrecoverable: violated.
#  - theorem1 (no disturbances): the plan visits west (1) and east (4): holds. With assume: none
#    the run pushed onto p loses U at step 1, and east is never visited: violated.
format: syncguard/1
name: depot-spur
horizon: 4
graph:
  nodes: {n0: [0, 0], n1: [1, 0], n2: [2, 0], n3: [3, 0], p: [0, 1]}
  edges: [[n0, n1], [n1, n2], [n2, n3], [n0, p]]
  regions:
    depot: [n1]
agents:
  U: {kind: uav, start: n1}
sync:
  U: [{at: depot}]
tasks:
  - {id: west, at: [n0]}
  - {id: east, at: [n3]}
disturbances:
  envelope: {agents: [U], steps: [1, 1], radius: 1, max_events: 1}
check:
  - {property: sync, agent: U, expect: holds}
  - {property: sync, agent: U, assume: none, expect: violated}
  - {property: recoverability, until_sync: true, expect: violated}
  - {property: theorem1, expect: holds}
  - {property: theorem1, assume: none, expect: violated}
