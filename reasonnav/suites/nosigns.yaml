# A building with no signs: only people and doors help.
name: nosigns
# Time-limit rule (reasonnav.evaluation.scaled_time_limit, docs/benchmark.md): 900 s per 100 m of
# shortest path, never less than 900 s; the tables also give the successes within 900 s.
time_limit_scale_m: 100
tasks:
  - {id: n01, world: nosigns, goal: "auto-far", seed: 0}
  - {id: n02, world: nosigns, goal: "auto-far", seed: 1}
  - {id: n03, world: nosigns, goal: "auto-mid", seed: 2}
  - {id: n04, world: nosigns, goal: "auto-mid", seed: 3}
