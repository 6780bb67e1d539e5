# The paper's Fig. 2 storyline: two UAVs (A1, A2) and a UGV (G). A road (G's only ground)
# runs from depot D0 to depots D2 and D3; the UAVs fly a northern (A1) and a southern (A2)
# corridor and meet the road only at depots, so a UAV is in sync exactly at a depot.
#
#      n1 ── n2 ── n3 ── D3 ── n5          north corridor (A1), site "north" at n5
#      │                 │
#      D0 ── r1 ── r2 ── r3 ── r4          the road (G)
#      │                       │
#      e1 ── D1 ── e3 ── D2 ── e5          south corridor (A2), site "south" at e5
#
# Both sites are 5 hops away along the only paths, so every makespan-optimal plan sends A1
# D0→n1→n2→n3→D3→n5 and A2 D0→e1→D1→e3→D2→e5: all in sync at step 0; no UAV in sync at
# step 1; A2 is to sync at D1 at step 2, but the schedule pushes it one hop ahead to e3, so it
# misses that sync and recovers (n* = 1); at step 4 everyone is in sync again (A1 at D3, A2 at
# D2). tests/test_case_fig2_demo.py asserts this step by step, with a scripted plan and with
# the real planner.
format: syncguard/1
name: fig2-demo
horizon: 8
graph:
  nodes:
    D0: [0, 1]
    n1: [1, 2]
    n2: [2, 2]
    n3: [3, 2]
    D3: [4, 2]
    n5: [5, 2]
    r1: [1, 1]
    r2: [2, 1]
    r3: [3, 1]
    r4: [4, 1]
    e1: [1, 0]
    D1: [2, 0]
    e3: [3, 0]
    D2: [4, 0]
    e5: [5, 0]
  edges: [[D0, n1], [n1, n2], [n2, n3], [n3, D3], [D3, n5],
          [D0, r1], [r1, r2], [r2, r3], [r3, r4], [r4, D3], [r4, D2],
          [D0, e1], [e1, D1], [D1, e3], [e3, D2], [D2, e5]]
  regions:
    road:  [D0, r1, r2, r3, r4, D2, D3]
    north: [D0, n1, n2, n3, D3, n5]
    south: [D0, e1, D1, e3, D2, e5]
    depot: [D0, D1, D2, D3]
agents:
  G:  {kind: ugv, start: D0, nodes: road}
  A1: {kind: uav, start: D0, nodes: north,
       energy: {capacity: 6, move_cost: 1, wait_cost: 1, recharge: {rate: 3, at: depot, with: [G]}}}
  A2: {kind: uav, start: D0, nodes: south,
       energy: {capacity: 6, move_cost: 1, wait_cost: 1, recharge: {rate: 3, at: depot, with: [G]}}}
sync:                            # G is not listed: it is always in sync (a permanent link)
  A1: [{at: depot}, {with: G}]
  A2: [{at: depot}, {with: G}]
tasks:
  - {id: north, at: [n5], kinds: [uav]}
  - {id: south, at: [e5], kinds: [uav]}
planner: {algorithm: alg3, objective: makespan, replan_every: 1, seed: 0}
disturbances:
  envelope: {agents: [A1, A2], steps: [1, 6], radius: 1, energy_loss: 0, max_events: 1}
  schedule: [{step: 2, agent: A2, to: e3}]
check:                           # what the verifier finds (case_studies/README.md explains each)
  - {property: plan, expect: holds}
  - {property: theorem1, expect: holds}
  - {property: theorem1, assume: none, expect: holds}
  - {property: sync, agent: A2, expect: violated}   # a push *ahead* onto D1 at step 1: early sync
  - {property: sync, agent: A2, assume: none, expect: violated}   # pushed back at step 1 or 2
  - {property: sync, agent: A1, expect: holds}   # pushed ahead onto D3, it keeps its plan's tail
  - {property: satisfaction, agent: A1, expect: vacuous}   # no site before A1's k* = 4
  - {property: satisfaction, agent: A1, from: 4, expect: violated}   # a push before `from`
  - {property: theorem2, expect: vacuous}   # no agent visits a site before its next sync
  - {property: theorem2, from: 4, expect: holds}
  - {property: recoverability, until_sync: true, expect: violated}
