# The search benchmark with two events per run: the Fig. 2 demo (case_studies/fig2_demo/
# scenario.yaml, whose comment draws the map) with `max_events: 2` and its searched checks, to
# measure state merging and passes that do not walk the lower passes again
# (src/syncguard/verifier/search.py; benchmarks/RESULTS.md, "State merging under plans: own").
format: syncguard/1
name: fig2-demo-two-events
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
  envelope: {agents: [A1, A2], steps: [1, 6], radius: 1, energy_loss: 0, max_events: 2}
check:
  - {property: theorem1, assume: none}
  - {property: sync, agent: A1}
  - {property: sync, agent: A2, assume: none}
  - {property: satisfaction, agent: A1, from: 4}
  - {property: theorem2, from: 4}
  - {property: theorem2, from: 4, assume: none}
