# expect: 10 agents: needs at least 1 item
format: syncguard/1
name: t
horizon: 6
graph:
  nodes: {a: [0, 0], b: [1, 0], c: [2, 0]}
  edges: [[a, b], [b, c]]
  regions:
    depot: [b]
agents: {}
