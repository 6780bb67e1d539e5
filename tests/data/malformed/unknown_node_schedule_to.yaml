# expect: 15 disturbances.schedule[0].to: unknown node 'nowhere'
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
disturbances:
  envelope: {agents: [U], steps: [1, 4], radius: 1, energy_loss: 1, max_events: 1}
  schedule: [{step: 2, agent: U, to: nowhere}]
