# Names that look like graphviz HTML-like labels: they must be drawn as text, never as markup
# (an <a href="javascript:..."> link or an <img> that makes graphviz read a local file).
format: syncguard/1
name: '<a xlink:href="javascript:alert(1)">mission</a>'
horizon: 6
graph:
  nodes: {'<img src="/etc/passwd"/>': [0, 0], n1: [1, 0], '<B>n2</B>': [2, 0], n3: [3, 0], n4: [4, 0]}
  edges: [['<img src="/etc/passwd"/>', n1], [n1, '<B>n2</B>'], ['<B>n2</B>', n3], [n3, n4]]
  regions:
    '<I>depot</I>': ['<B>n2</B>']
agents:
  '<U>': {kind: uav, start: '<B>n2</B>'}
sync:
  '<U>': [{at: '<I>depot</I>'}]
tasks:
  - {id: '<a href="x">west</a>', at: ['<img src="/etc/passwd"/>']}
  - {id: east, at: [n4]}
planner: {algorithm: alg3, objective: makespan}
disturbances:
  envelope: {agents: ['<U>'], steps: [1, 3], radius: 1, energy_loss: 0, max_events: 1}
check:
  - {property: sync, agent: '<U>', expect: violated}
