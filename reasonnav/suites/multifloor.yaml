# Multi-floor: the goal is on another floor, reached by the elevator skill.
name: multifloor
# Time-limit rule (reasonnav.evaluation.scaled_time_limit, docs/benchmark.md): 900 s per 100 m of
# shortest path, never less than 900 s; the tables also give the successes within 900 s.
time_limit_scale_m: 100
tasks:
  - {id: m01, world: two_floor, goal: "203"}
  - {id: m02, world: two_floor, goal: "204"}
  - {id: m03, world: "generate:seed=7,rooms=40,floors=2", goal: "auto-other-floor"}
  - {id: m04, world: "generate:seed=8,rooms=60,floors=3", goal: "auto-other-floor"}
