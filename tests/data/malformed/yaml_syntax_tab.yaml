# expect: 6 -: YAML syntax error
format: syncguard/1
name: t
horizon: 6
graph:
	grid: {width: 2, height: 2}
agents:
  U: {kind: uav, start: b, energy: {capacity: 4, recharge: {rate: 2, at: depot}}}
  G: {kind: ugv, start: a}
