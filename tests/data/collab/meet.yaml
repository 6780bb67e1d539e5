# Two UAVs must meet at the site meet (n2, count: 2) of the line n0-n1-n2-n3-n4 within H = 2.
# U starts at n0, V at n4; n2 is also their depot (sync: at depot). Each is 2 hops from n2, so
# the earliest step with both on n2 is 2: the plan at step 0 is U n0 n1 n2, V n4 n3 n2, of
# makespan 2 (at step 1 neither is on n2, and one agent alone does not satisfy the site).
#  - plan: step 0 has a plan: holds.
#  - theorem1 (no disturbances, Alg. 1): both are on n2 at step 2: holds.
#  - The envelope has one event: V at step 1 (intended n3) pushed by 1 hop, onto n2 or n4.
#    Onto n2, V is early and in sync; U is still at n1 as planned and reaches n2 at step 2,
#    where V waits: the site is met at step 2. Onto n4, V is out of sync (n4 is not the depot)
#    and cannot rejoin its eigen plan (n2 at step 2 is 2 hops from n4, and H − 1 = 1 step is
#    left): it is unrecoverable out of sync, so lost at step 1 — it "arrives" at step 3, after
#    the horizon. U alone on n2 at step 2 does not satisfy a count-2 site: meet is never met.
#  - theorem2: i_max = U (k*_U = k'_U = 2, the tie with V goes to the agent listed first);
#    conditions 2 and 3 speak of U's disturbances only, and U has none, so the hypothesis holds
#    in the pushed-onto-n4 run, whose conclusion fails: violated (Theorem 2 says nothing about
#    a collaborative site's other agents).
#  - satisfaction for U: k*_U = 2, k'_U = 2, X̂' = meet (the plan has both UAVs there at 2);
#    only U's disturbances count (none), and at k' = 2 U is on n2 but V is lost: violated.
#  - satisfaction for V: its own disturbance at κ = 1 onto n4 is unrecoverable, which the
#    hypothesis excludes; onto n2 and undisturbed, both are on n2 at 2: holds.
format: syncguard/1
name: collab-meet
horizon: 2
graph:
  nodes: {n0: [0, 0], n1: [1, 0], n2: [2, 0], n3: [3, 0], n4: [4, 0]}
  edges: [[n0, n1], [n1, n2], [n2, n3], [n3, n4]]
  regions:
    depot: [n2]
agents:
  U: {kind: uav, start: n0}
  V: {kind: uav, start: n4}
sync:
  U: [{at: depot}]
  V: [{at: depot}]
tasks:
  - {id: meet, at: [n2], kinds: [uav], count: 2}
planner: {algorithm: alg3, objective: makespan}
disturbances:
  envelope: {agents: [V], steps: [1, 1], radius: 1, energy_loss: 0, max_events: 1}
check:
  - {property: plan, expect: holds}
  - {property: theorem1, expect: holds}
  - {property: theorem2, expect: violated}
  - {property: satisfaction, agent: U, expect: violated}
  - {property: satisfaction, agent: V, expect: holds}
