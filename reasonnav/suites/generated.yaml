# Generated buildings of growing size: small, about 80 m, and 200+ rooms.
name: generated
# Time-limit rule (reasonnav.evaluation.scaled_time_limit, docs/benchmark.md): 900 s per 100 m of
# shortest path, never less than 900 s; the tables also give the successes within 900 s.
time_limit_scale_m: 100
tasks:
  - {id: g-small-1, world: "generate:seed=1,rooms=16,floors=1", goal: "auto-far"}
  - {id: g-small-2, world: "generate:seed=2,rooms=16,floors=1", goal: "auto-far"}
  - {id: g-80m-1, world: "generate:seed=3,rooms=40,floors=1", goal: "auto-far"}
  - {id: g-80m-2, world: "generate:seed=4,rooms=48,floors=1", goal: "auto-far"}
  - {id: g-200-1, world: "generate:seed=5,rooms=200,floors=1", goal: "auto-far"}
  - {id: g-200-2, world: "generate:seed=6,rooms=220,floors=1", goal: "auto-far"}
