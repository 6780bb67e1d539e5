# A mission whose success probability is known by construction: one UAV flies three cells to
# its site; a gust can hit it only at step 1, with probability 0.3, and drains more energy than
# it has, so it is lost. P(task) = P(no gust at step 1) = 0.7 exactly.
format: syncguard/1
name: gust-once
horizon: 5
graph:
  nodes: {a: [0, 0], b: [1, 0], c: [2, 0], d: [3, 0]}
  edges: [[a, b], [b, c], [c, d]]
  regions:
    base: [a]
agents:
  U: {kind: uav, start: a, energy: {capacity: 9, move_cost: 1, wait_cost: 1}}
sync:
  U: [{at: base}]
tasks:
  - {id: far, at: [d]}
planner: {algorithm: alg3, objective: makespan}
disturbances:
  random:
    uav: {probability: 0.3, steps: [1, 1], radius: 0, energy_loss: 20}
check:
  - {property: plan, expect: holds}
