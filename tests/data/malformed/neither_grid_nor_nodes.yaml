# expect: 5 graph: needs either grid
format: syncguard/1
name: t
horizon: 6
graph:
  regions: {}
agents:
  U: {kind: uav, start: a}
