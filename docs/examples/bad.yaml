# docs/examples/first_mission.yaml with five typical mistakes, for the README's `validate` example.
format: syncguard/1
name: first-mission
horizon: 10
graph:
  grid: {width: 5, height: 3}
  regions:
    road:  ["0,1", "1,1", "2,1", "3,1", "4,1"]
    depot: ["0,1"]
agents:
  G: {kind: ugv, start: "0,1", nodes: road}
  U: {kind: uav, start: "0,O",
      energy: {capacity: -6, move_cost: 1, wait_cost: 0, recharge: {rate: 2, at: depots, with: [G]}}}
sync:
  U: [{at: depot}, {with: G}]
  V: [{at: depot}]
tasks:
  - {id: ne, at: ["5,2"], kinds: [uav]}
  - {id: se, at: ["4,0"], kind: [uav]}
