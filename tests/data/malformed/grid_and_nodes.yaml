# expect: 7 graph.nodes: give either grid or nodes, not both
format: syncguard/1
name: t
horizon: 6
graph:
  grid: {width: 3, height: 1}
  nodes: {a: [0, 0]}
agents:
  U: {kind: uav, start: a}
