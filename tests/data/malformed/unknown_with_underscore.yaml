# expect: 11 agents.U.energy.recharge.with_: unknown key 'with_'
format: syncguard/1
name: t
horizon: 6
graph:
  nodes: {a: [0, 0], b: [1, 0], c: [2, 0]}
  edges: [[a, b], [b, c]]
  regions:
    depot: [b]
agents:
  U: {kind: uav, start: b, energy: {capacity: 4, recharge: {rate: 1, with_: [U]}}}
