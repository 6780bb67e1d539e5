# A site only a UGV may satisfy lies off the road the UGV is confined to: no plan satisfies
# Ξ^0, so `plan` is violated (the explanation names the site). Every per-run property is then
# vacuous: the run ends at step 0 without a plan, so k* does not exist (sync) and there is no
# plan at from (theorem1); recoverability has no undisturbed run to disturb: vacuous.
format: syncguard/1
name: ugv-site
horizon: 4
graph:
  nodes: {r0: [0, 0], r1: [1, 0], field: [1, 1]}
  edges: [[r0, r1], [r1, field]]
  regions:
    road: [r0, r1]
agents:
  G: {kind: ugv, start: r0, nodes: road}
  A: {kind: uav, start: r0}
sync:
  A: [{with: G}]
tasks:
  - {id: look, at: [field], kinds: [ugv]}
disturbances:
  envelope: {agents: [A], steps: [1, 2], radius: 1, max_events: 1}
check:
  - {property: plan, expect: violated}
  - {property: theorem1, expect: vacuous}
  - {property: sync, agent: A, expect: vacuous}
  - {property: recoverability, until_sync: true, expect: vacuous}
