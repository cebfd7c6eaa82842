# A building with no signs: only people and doors help.
name: nosigns
tasks:
  - {id: n01, world: nosigns, goal: "auto-far", seed: 0}
  - {id: n02, world: nosigns, goal: "auto-far", seed: 1}
  - {id: n03, world: nosigns, goal: "auto-mid", seed: 2}
  - {id: n04, world: nosigns, goal: "auto-mid", seed: 3}
