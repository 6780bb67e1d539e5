# expect: 7 graph.edges: a grid has its own 4-neighbour edges
format: syncguard/1
name: t
horizon: 6
graph:
  grid: {width: 3, height: 1}
  edges: [["0,0", "1,0"]]
agents:
  U: {kind: uav, start: "0,0"}
