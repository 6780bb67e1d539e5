# Radio links instead of meeting: two UAVs leave a base; a UAV is in sync when the team's radios
# connect it to the base, directly or through the other UAV, with every link at most 1 cell
# long (docs/semantics.md, "Relays"). The site "pair" needs both UAVs on it at the same step
# (count: 2). In the README's plan, U2 on 2,1 at step 2 is two cells from the base and in sync
# only through U1 on 1,1.
format: syncguard/1
name: relay-mission
horizon: 10
graph:
  grid: {width: 5, height: 3}          # nodes "x,y", x in 0..4, y in 0..2; 1 cell = 1 unit
  regions:
    base: ["0,1"]
agents:
  U1: {kind: uav, start: "0,1"}
  U2: {kind: uav, start: "0,1"}
sync:
  U1: [{relay: {within: 1}, ground: base}]
  U2: [{relay: {within: 1}, ground: base}]
tasks:
  - {id: east, at: ["4,1"], kinds: [uav]}
  - {id: pair, at: ["1,1", "2,1"], kinds: [uav], count: 2}
disturbances:
  envelope: {agents: [U1, U2], steps: [1, 8], radius: 1, max_events: 1}
check:
  - {property: plan, expect: holds}
  - {property: sync, agent: U2, expect: holds}
  - {property: theorem2, expect: holds}
