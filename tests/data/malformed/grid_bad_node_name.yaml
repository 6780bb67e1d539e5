# expect: 8 agents.U.start: unknown node '3,0' (did you mean
format: syncguard/1
name: t
horizon: 6
graph:
  grid: {width: 3, height: 1}
agents:
  U: {kind: uav, start: "3,0"}
