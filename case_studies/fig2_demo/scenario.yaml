# The paper's Fig. 2 storyline: two UAVs (A1, A2) and a UGV (G) on a road with two depots.
# All three start in sync at depot 0,1; at step 1 no UAV is in sync; at step 2 A2 is to meet
# G at 1,1 but a disturbance pushes it to 1,0 (it recovers); at step 4 everyone syncs again.
# (The planner that reproduces the storyline arrives with the planner issue; until then the
# tests drive this scenario with a scripted plan: tests/test_case_fig2_demo.py.)
format: syncguard/1
name: fig2-demo
horizon: 12
graph:
  grid: {width: 6, height: 3}
  regions:
    road:  ["0,1", "1,1", "2,1", "3,1", "4,1", "5,1"]
    depot: ["0,1", "5,1"]
agents:
  G:  {kind: ugv, start: "0,1", nodes: road}
  A1: {kind: uav, start: "0,1", energy: {capacity: 8, move_cost: 1, wait_cost: 1,
                                         recharge: {rate: 3, at: depot, with: [G]}}}
  A2: {kind: uav, start: "0,1", energy: {capacity: 8, move_cost: 1, wait_cost: 1,
                                         recharge: {rate: 3, at: depot, with: [G]}}}
sync:                            # G is not listed: it is always in sync
  A1: [{at: depot}, {with: G}]
  A2: [{at: depot}, {with: G}]
tasks:
  - {id: s1, at: ["1,0"], kinds: [uav]}
  - {id: s2, at: ["4,2"], kinds: [uav]}
task_updates:
  - {step: 6, add: [{id: s3, at: ["5,0"], kinds: [uav]}]}
planner: {algorithm: alg3, objective: makespan, replan_every: 1, seed: 0}
disturbances:
  envelope: {agents: [A1, A2], steps: [1, 10], radius: 1, energy_loss: 0, max_events: 1}
  schedule: [{step: 2, agent: A2, to: "1,0"}]
check:
  - {property: plan, expect: holds}
