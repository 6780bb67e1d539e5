# expect: 17 task_updates[1].remove[0]: only added at step 4
format: syncguard/1
name: t
horizon: 6
graph:
  nodes: {a: [0, 0], b: [1, 0], c: [2, 0]}
  edges: [[a, b], [b, c]]
  regions:
    depot: [b]
agents:
  U: {kind: uav, start: b, energy: {capacity: 4, recharge: {rate: 2, at: depot}}}
  G: {kind: ugv, start: a}
tasks:
  - {id: s1, at: [a]}
task_updates:
  - {step: 4, add: [{id: s2, at: [c]}]}
  - {step: 2, remove: [s2]}
