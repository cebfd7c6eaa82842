# Two storeys (levels 1 and 2), each one 12 m corridor with four rooms, joined by one elevator at
# the corridor's east end. A person waits near the elevator on each floor. The robot starts on 1.
name: two_floor
description: Two floors (rooms 101-104 and 201-204) joined by one elevator; start on floor 1.
wall_thickness: 0.2
floors:
  - level: 1
    corridors:
      - {id: F1_C1, rect: [0.0, 0.0, 12.0, 2.4]}
    rooms:
      - {number: "101", rect: [1.0, 2.6, 5.0, 6.6], door: {wall: south, offset: 2.0}, zone: reception, kind: reception}
      - {number: "103", rect: [6.5, 2.6, 10.5, 6.6], door: {wall: south, offset: 2.0}, zone: consultation, kind: office}
      - {number: "102", rect: [1.0, -4.2, 5.0, -0.2], door: {wall: north, offset: 2.0}, zone: waiting, kind: waiting}
      - {number: "104", rect: [6.5, -4.2, 10.5, -0.2], door: {wall: north, offset: 2.0}, zone: examination,
         kind: examination}
    signs:
      # North wall, face south: the viewer looks north, left = west, right = east (the elevator).
      - id: F1_S1
        pos: [5.75, 2.25]
        facing: -90.0
        rows:
          - {arrow: left, text: "101-102"}
          - {arrow: right, text: "103-104"}
          - {arrow: right, text: "201-204 Elevator"}
    posters:
      - {id: F1_P1, pos: [5.75, 0.15], facing: 90.0, text: "Lift 2 out of order"}
    npcs:
      - {id: F1_nurse, name: Nurse Kim, role: nurse, pos: [10.6, 1.2], yaw: 180.0,
         knows: ["101", "102", "103", "104", "201", "202", "203", "204"]}
  - level: 2
    corridors:
      - {id: F2_C1, rect: [0.0, 0.0, 12.0, 2.4]}
    rooms:
      - {number: "201", rect: [1.0, 2.6, 5.0, 6.6], door: {wall: south, offset: 2.0}, zone: consultation, kind: office,
         occupant: Dr. Lee}
      - {number: "203", rect: [6.5, 2.6, 10.5, 6.6], door: {wall: south, offset: 2.0}, zone: consultation,
         kind: office}
      - {number: "202", rect: [1.0, -4.2, 5.0, -0.2], door: {wall: north, offset: 2.0}, zone: examination,
         kind: examination}
      - {number: "204", rect: [6.5, -4.2, 10.5, -0.2], door: {wall: north, offset: 2.0}, zone: patient, kind: patient}
    npcs:
      - {id: F2_doctor, name: Dr. Lee, role: doctor, pos: [10.6, 1.2], yaw: 180.0, knows: ["201", "203"]}
elevators:
  # The car sits east of the corridor's end wall; its door (west side) opens onto the corridor.
  - id: E1
    rect: [12.2, 0.2, 14.2, 2.2]
    door: {wall: west, offset: 1.0, width: 1.0}
    floors: [1, 2]
    travel_time: 4.0
staff:
  Dr. Lee: "201"
start: {floor: 1, x: 1.0, y: 1.2, yaw: 0.0}
