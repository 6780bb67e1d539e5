# Lemma 2 read literally fails under its own hypothesis. Graph d - m - s and m - x; the depot is
# {d, x}; U starts on d; sites: s (node s) and t (node x); H = 4. Visiting both takes 4 moves:
# d m s m x (s at 2, t at 4) or its mirror d m x m s (t at 2, s at 4); the verdicts below are the
# same for both plans.
#  - Plan d m s m x: k*_U = 4 (x), k'_U = 4, X̂' = t. At step 1 U (intended m) is pushed onto x:
#    n* = 2 (eigen(3) = m: x m), within k' − κ = 3, so the hypothesis holds. But x is a depot:
#    U syncs at 1 (t is uploaded and confirmed) and receives the new plan x m s (s by 3); at
#    step 4 it is on m or s, not on x: satisfaction is violated (and sync: not on a depot at 4).
#  - Mirror d m x m s: k*_U = 2 (x), k'_U = 2, X̂' = t. The same push onto x has n* = 1 (wait on
#    x), within k' − κ = 1; U syncs at 1, the new plan x m s puts it on m at 2: violated again.
format: syncguard/1
name: second-depot
horizon: 4
graph:
  nodes: {d: [0, 0], m: [1, 0], s: [2, 0], x: [1, 1]}
  edges: [[d, m], [m, s], [m, x]]
  regions:
    depot: [d, x]
agents:
  U: {kind: uav, start: d}
sync:
  U: [{at: depot}]
tasks:
  - {id: s, at: [s]}
  - {id: t, at: [x]}
disturbances:
  envelope: {agents: [U], steps: [1, 1], radius: 1, max_events: 1}
check:
  - {property: plan, expect: holds}
  - {property: satisfaction, agent: U, expect: violated}
  - {property: sync, agent: U, expect: violated}
