# plans: every-optimal finds a Lemma 1 violation that syncguard's own planner does not make: an
# early sync at the depot gets a new plan, and one of the optimal new plans leaves the depot
# before k*. U (battery 3, move and wait cost 1, +1 per step waiting on the depot d) flies the
# line a - x - d - s to the site s; V (always in sync) drives v0 .. v4 to the site v4, which
# fixes the makespan at H = 4, so U has slack.
#  - τ^0 for U is a x d d s (every other way to s runs out of energy): k*_U = 2.
#  - Envelope: one event, U at step 1 (intended x/e2). Pushed ahead onto d (d/e2), it is
#    1-step recoverable (wait on d: d/e3 ≥ the planned d/e1), so the hypothesis holds; U is in
#    sync on d at step 1 and gets a new plan from d/e2 at step 1. The plans reaching s by 4
#    with energy ≥ 0 are d d s s, d s d d, d d d s, d d s d — all optimal (makespan 4, V's).
#  - own: 𝒪's canonical plan is d d s s (its last transitions are waits; d s d d moves at
#    1→2), so U is on d at k* = 2: sync holds (pushed back onto a, U is unrecoverable and lost:
#    excluded by the hypothesis).
#  - every-optimal: the new plan d s d d puts U on s at k* = 2: sync is violated.
#  - assume: none: the push back onto a loses U off the depot: violated under both.
format: syncguard/1
name: eo-early-depot-plans
horizon: 4
graph:
  nodes:
    a: [0, 0]
    x: [1, 0]
    d: [2, 0]
    s: [3, 0]
    v0: [0, 1]
    v1: [1, 1]
    v2: [2, 1]
    v3: [3, 1]
    v4: [4, 1]
  edges: [[a, x], [x, d], [d, s], [v0, v1], [v1, v2], [v2, v3], [v3, v4]]
  regions:
    depot: [d]
    line: [a, x, d, s]
    far: [v0, v1, v2, v3, v4]
agents:
  U: {kind: uav, start: a, nodes: line,
      energy: {capacity: 3, move_cost: 1, wait_cost: 1, recharge: {rate: 1, at: depot}}}
  V: {kind: ugv, start: v0, nodes: far}
sync:
  U: [{at: depot}]
tasks:
  - {id: east, at: [s], kinds: [uav]}
  - {id: far, at: [v4], kinds: [ugv]}
disturbances:
  envelope: {agents: [U], steps: [1, 1], radius: 1, max_events: 1}
check:
  - {property: sync, agent: U, expect: holds}
  - {property: sync, agent: U, plans: every-optimal, expect: violated}
  - {property: sync, agent: U, assume: none, expect: violated}
  - {property: sync, agent: U, assume: none, plans: every-optimal, expect: violated}
