# The worked example of docs/floorplan.md ("Writing a building, step by step"): a one-floor clinic
# written from scratch. A 20 m east-west corridor with a north wing at x 9-11.4; rooms 201-208 on
# the main corridor, 209-215 along the wing; one sign at the junction written by compass direction.
name: clinic
description: One floor, rooms 201-215, a main corridor and a north wing, a compass-written sign, two people.
wall_thickness: 0.2
floors:
  - level: 2
    corridors:
      - {id: main, rect: [0.0, 0.0, 20.0, 2.4]}
      - {id: wing, rect: [9.0, 2.4, 11.4, 14.0]}
    rooms:
      # North side of the main corridor: one wall thickness (0.2 m) above its y_max of 2.4.
      - {number: "201", rect: [1.0, 2.6, 5.0, 6.6], door: {wall: south, offset: 2.0}, kind: reception}
      - {number: "203", rect: [5.4, 2.6, 8.8, 6.6], door: {wall: south, offset: 1.7}}
      - {number: "205", rect: [11.6, 2.6, 15.6, 6.6], door: {wall: south, offset: 2.0}}
      - {number: "207", rect: [16.0, 2.6, 19.8, 6.6], door: {wall: south, offset: 1.9}}
      # South side: 0.2 m below the corridor's y_min of 0.
      - {number: "202", rect: [1.0, -4.2, 5.0, -0.2], door: {wall: north, offset: 2.0}, kind: waiting}
      - {number: "204", rect: [5.4, -4.2, 9.4, -0.2], door: {wall: north, offset: 2.0}}
      - {number: "206", rect: [10.0, -4.2, 14.0, -0.2], door: {wall: north, offset: 2.0}}
      - {number: "208", rect: [14.4, -4.2, 19.8, -0.2], door: {wall: north, offset: 2.7}}
      # Along the wing: west side ends 0.2 m before x 9.0, east side starts 0.2 m after x 11.4.
      - {number: "209", rect: [5.0, 7.0, 8.8, 10.5], door: {wall: east, offset: 1.75}}
      - {number: "211", rect: [11.6, 7.0, 15.6, 10.5], door: {wall: west, offset: 1.75}}
      - {number: "213", rect: [5.0, 10.9, 8.8, 13.8], door: {wall: east, offset: 1.45}, occupant: Dr. Okafor}
      - {number: "215", rect: [11.6, 10.9, 15.6, 13.8], door: {wall: west, offset: 1.45}}
    signs:
      # On the main corridor's south wall at the junction, face north (90): written by compass
      # direction, converted on load to the arrows a viewer facing the sign sees.
      - id: junction
        pos: [10.2, 0.15]
        facing: 90.0
        west: ["201-204 Reception, Waiting"]
        east: ["205-208"]
        north: ["209-215 Offices"]
    posters:
      - {id: visiting, pos: [17.0, 2.25], facing: -90.0, text: "Visiting hours 2-8 pm"}
    npcs:
      - {id: nurse, name: Nurse Diaz, role: nurse, pos: [15.0, 1.2], yaw: 180.0,
         knows: ["201", "202", "203", "204", "205", "206", "207", "208", "209", "211", "213", "215"]}
      - {id: visitor, name: Sam, role: patient, pos: [10.2, 8.0], yaw: -90.0, knows: ["201", "202"]}
staff:
  Dr. Okafor: "213"
start: {floor: 2, x: 1.0, y: 1.2, yaw: 0.0}
