# The Fig. 2 demo mission (scenario.yaml beside it) under a random disturbance model instead of
# the verification envelope: each UAV is hit by a gust with probability 0.1 at every step, pushed
# up to one hop off its intended node and losing 0, 1 or 2 energy quanta (probability .6/.3/.1).
# `syncguard estimate` answers the two entries below from seeded runs (docs/estimate.md); the
# README's "Estimate" section shows its output.
format: syncguard/1
name: fig2-demo-random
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
  random:                        # wind gusts: any number per run, drawn per UAV and step
    uav: {probability: 0.1, radius: {uniform: [0, 1]}, energy_loss: {weights: [6, 3, 1]}}
check:                           # for `syncguard estimate` (verify leaves these out)
  - {property: estimate, expect: {at_least: 0.5}}            # P(both sites visited by H)
  - {property: estimate, of: sync, agent: A2, runs: 200}      # P(A2 in sync at its k*)
