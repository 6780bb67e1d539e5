# expect: 7 -: YAML syntax error
format: syncguard/1
name: t
horizon: 6
graph:
  nodes: {a: [0, 0], b: [1, 0]
  edges: []
agents:
  U: {kind: uav, start: b, energy: {capacity: 4, recharge: {rate: 2, at: depot}}}
  G: {kind: ugv, start: a}
