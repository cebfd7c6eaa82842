# A tiny test world: one 12 m x 2.4 m corridor running east-west, four 4 m x 4 m rooms,
# odd numbers on the north side, even numbers on the south side, one sign, one poster, one nurse.
name: small
description: One corridor with rooms 101-104 (odd north, even south), a sign, a poster and a nurse.
wall_height: 3.0
wall_thickness: 0.2
floor_height: 4.0
floors:
  - level: 1
    corridors:
      - id: C1
        rect: [0.0, 0.0, 12.0, 2.4]
    rooms:
      - number: "101"
        rect: [1.0, 2.6, 5.0, 6.6]
        door: {wall: south, offset: 2.0, width: 1.0}
        zone: consultation
        kind: office
      - number: "103"
        rect: [6.5, 2.6, 10.5, 6.6]
        door: {wall: south, offset: 2.0, width: 1.0}
        zone: consultation
        kind: office
        occupant: Dr. Lee
      - number: "102"
        rect: [1.0, -4.2, 5.0, -0.2]
        door: {wall: north, offset: 2.0, width: 1.0}
        zone: examination
        kind: examination
      - number: "104"
        rect: [6.5, -4.2, 10.5, -0.2]
        door: {wall: north, offset: 2.0, width: 1.0}
        zone: examination
        kind: examination
    signs:
      # On the north wall between 101 and 103, face pointing south into the corridor. A viewer
      # facing it looks north: left = west, right = east.
      - id: S1
        pos: [5.75, 2.25]
        facing: -90.0
        rows:
          - {arrow: left, text: "101-102"}
          - {arrow: right, text: "103-104"}
    posters:
      - id: P1
        pos: [5.75, 0.15]
        facing: 90.0
        text: "Flu clinic 3-5 pm"
    npcs:
      - id: N1
        name: Nurse Kim
        role: nurse
        pos: [9.0, 1.2]
        yaw: 180.0
        knows: ["101", "102", "103", "104"]
staff:
  Dr. Lee: "103"
start: {floor: 1, x: 1.0, y: 1.2, yaw: 0.0}
