# expect: 6 graph.grid.width: must be >= 1
format: syncguard/1
name: t
horizon: 6
graph:
  grid: {width: 0, height: 1}
agents:
  U: {kind: uav, start: "0,0"}
