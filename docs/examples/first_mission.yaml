# A first mission of one's own: a UGV drives the middle row of a 5x3 grid, a UAV with a small
# battery visits two sites and recharges on the UGV or at the depot; the UGV has a site of its
# own. The README's tour starts here.
format: syncguard/1
name: first-mission
horizon: 10
graph:
  grid: {width: 5, height: 3}          # nodes "x,y", x in 0..4, y in 0..2
  regions:
    road:  ["0,1", "1,1", "2,1", "3,1", "4,1"]
    depot: ["0,1"]
agents:
  G: {kind: ugv, start: "0,1", nodes: road}
  U: {kind: uav, start: "0,1",
      energy: {capacity: 6, move_cost: 1, wait_cost: 0, recharge: {rate: 2, at: depot, with: [G]}}}
sync:
  U: [{at: depot}, {with: G}]          # G is not listed: it is always in sync
tasks:
  - {id: ne, at: ["4,2"], kinds: [uav]}
  - {id: sw, at: ["1,0"], kinds: [uav]}
  - {id: east, at: ["4,1"], kinds: [ugv]}
disturbances:
  envelope: {agents: [U], steps: [1, 8], radius: 1, energy_loss: 1, max_events: 1}
check:
  - {property: plan, expect: holds}
  - {property: sync, agent: U}
  - {property: theorem2}
  - {property: recoverability, until_sync: true}
