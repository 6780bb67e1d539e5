# expect: 3 name: must be a string, not an integer
format: syncguard/1
name: 5
horizon: 6
graph:
  nodes: {a: [0, 0], b: [1, 0], c: [2, 0]}
  edges: [[a, b], [b, c]]
  regions:
    depot: [b]
agents:
  U: {kind: uav, start: b, energy: {capacity: 4, recharge: {rate: 2, at: depot}}}
  G: {kind: ugv, start: a}
