# Multi-floor: the goal is on another floor, reached by the elevator skill.
name: multifloor
tasks:
  - {id: m01, world: two_floor, goal: "203"}
  - {id: m02, world: two_floor, goal: "204"}
  - {id: m03, world: "generate:seed=7,rooms=40,floors=2", goal: "auto-other-floor"}
  - {id: m04, world: "generate:seed=8,rooms=60,floors=3", goal: "auto-other-floor"}
