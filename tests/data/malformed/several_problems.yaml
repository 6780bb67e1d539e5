# expect: 11 horizon: must be an integer, not a string ('six')
# expect: 17 agents.U.energy.capcity: unknown key 'capcity'
# expect: 18 agents.G.start: unknown node 'zz'
# expect: 20 sync.U[0].at: unknown region 'base'
# expect: 22 tasks[0].at[0]: unknown node 'q'
# expect: 23 tasks[1].id: site id 's1' is already used
# expect: 26 disturbances.schedule[0].step: outside the envelope's steps [1, 2]
# expect: 28 check[0]: property sync needs agent
format: syncguard/1
name: several
horizon: "six"
graph:
  nodes: {a: [0, 0], b: [1, 0]}
  edges: [[a, b]]
  regions: {depot: [a]}
agents:
  U: {kind: uav, start: a, energy: {capcity: 3}}
  G: {kind: ugv, start: zz}
sync:
  U: [{at: base}]
tasks:
  - {id: s1, at: [q]}
  - {id: s1, at: [b]}
disturbances:
  envelope: {agents: [U], steps: [1, 2]}
  schedule: [{step: 3, agent: U, to: b}]
check:
  - {property: sync}
