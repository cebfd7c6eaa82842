# A medium building with NO directional signs: only room labels, people and (distracting) posters help.
# Made once with `reasonnav world generate --seed 11 --rooms 26 --wings 2` and its signs removed.
name: nosigns
description: 'A medium building (spine and two wings, 26 rooms) with no signs: only people, doors and posters.'
floors:
- level: 1
  corridors:
  - id: F1_spine
    rect: [0.0, 0.0, 54.9, 2.4]
  - id: F1_wing1
    rect: [14.0, -20.1, 16.4, 0.0]
  - id: F1_wing2
    rect: [36.1, 2.4, 38.5, 19.4]
  rooms:
  - number: A101
    rect: [0.0, 2.6, 4.0, 6.8]
    door: {wall: south, offset: 2.02}
    zone: reception
    kind: reception
    label_side: left
  - number: A102
    rect: [21.6, 2.6, 25.4, 6.8]
    door: {wall: south, offset: 1.36}
    zone: reception
    kind: reception
    label_side: left
  - number: A103
    rect: [25.6, 2.6, 31.3, 6.8]
    door: {wall: south, offset: 2.73}
    zone: reception
    kind: reception
    label_side: left
  - number: A104
    rect: [43.7, 2.6, 47.1, 6.8]
    door: {wall: south, offset: 2.03}
    zone: reception
    label_side: left
  - number: A105
    rect: [47.3, 2.6, 51.0, 6.8]
    door: {wall: south, offset: 1.11}
    zone: reception
    kind: reception
    label_side: left
  - number: A106
    rect: [51.2, 2.6, 54.5, 6.8]
    door: {wall: south, offset: 2.16}
    zone: reception
    kind: reception
    label_side: left
  - number: A107
    rect: [49.4, -4.4, 53.9, -0.2]
    door: {wall: north, offset: 1.23}
    zone: reception
    kind: reception
    label_side: left
  - number: A108
    rect: [43.7, -4.4, 49.2, -0.2]
    door: {wall: north, offset: 3.82}
    zone: reception
    kind: reception
    label_side: left
  - number: A109
    rect: [21.6, -4.4, 25.4, -0.2]
    door: {wall: north, offset: 2.22, width: 1.2}
    zone: reception
    kind: reception
  - number: A110
    rect: [3.8, -4.4, 9.2, -0.2]
    door: {wall: north, offset: 1.75, width: 1.2}
    zone: reception
  - number: A111
    rect: [0.0, -4.4, 3.6, -0.2]
    door: {wall: north, offset: 1.87, width: 1.2}
    zone: reception
    kind: reception
  - number: A112
    rect: [-4.2, -0.8, -0.2, 3.2]
    door: {wall: east, offset: 2.0}
    zone: reception
    occupant: Dr. Quinn
  - number: B101
    rect: [9.6, -5.0, 13.8, -0.2]
    door: {wall: east, offset: 1.36}
    zone: consultation
  - number: B102
    rect: [16.6, -4.1, 20.8, -0.2]
    door: {wall: west, offset: 2.7}
    zone: consultation
  - number: B103
    rect: [9.6, -9.8, 13.8, -5.2]
    door: {wall: east, offset: 2.21}
    zone: consultation
    label_side: left
  - number: B104
    rect: [16.6, -9.7, 20.8, -4.3]
    door: {wall: west, offset: 2.46}
    zone: consultation
    label_side: left
    occupant: Dr. Olsen
  - number: B105
    rect: [9.6, -14.2, 13.8, -10.0]
    door: {wall: east, offset: 1.61}
    zone: consultation
    label_side: left
  - number: B106
    rect: [16.6, -15.5, 20.8, -9.9]
    door: {wall: west, offset: 1.53}
    zone: consultation
    label_side: left
  - number: B107
    rect: [9.6, -19.3, 13.8, -14.4]
    door: {wall: east, offset: 1.24}
    zone: consultation
    label_side: left
  - number: B108
    rect: [13.4, -24.3, 17.0, -20.3]
    door: {wall: north, offset: 1.7999999999999998, width: 1.2}
    zone: stairs
    kind: stairs
  - number: C101
    rect: [31.7, 2.6, 35.9, 6.8]
    door: {wall: east, offset: 1.12}
    zone: waiting
    kind: waiting
    label_side: left
  - number: C102
    rect: [38.7, 2.6, 42.9, 8.6]
    door: {wall: west, offset: 3.35}
    zone: waiting
    kind: waiting
  - number: C103
    rect: [31.7, 7.0, 35.9, 10.2]
    door: {wall: east, offset: 1.04}
    zone: waiting
    kind: waiting
  - number: C104
    rect: [38.7, 8.8, 42.9, 13.3]
    door: {wall: west, offset: 1.77}
    zone: waiting
    kind: waiting
  - number: C105
    rect: [31.7, 10.4, 35.9, 14.0]
    door: {wall: east, offset: 2.35}
    zone: waiting
    kind: waiting
    label_side: left
  - number: C106
    rect: [38.7, 13.5, 42.9, 18.6]
    door: {wall: west, offset: 1.98}
    zone: waiting
    kind: waiting
    label_side: left
  posters:
  - id: F1_P1
    pos: [17.85, 0.15]
    facing: 90.0
    text: Room 12 closed
  - id: F1_P2
    pos: [14.15, -2.25]
    facing: 0.0
    text: Yoga 6-7 pm
  - id: F1_P3
    pos: [14.15, -14.25]
    facing: 0.0
    text: Exit 1 closed
  npcs:
  - id: F1_npc1
    name: Dr. Olsen
    role: doctor
    pos: [37.3, 16.52]
    yaw: 90.0
    knows: [B104, A112]
  - id: F1_npc2
    name: Dr. Quinn
    role: doctor
    pos: [37.3, 4.68]
    yaw: -90.0
    knows: [A112, B104]
  - id: F1_npc3
    name: Nurse Novak
    role: nurse
    pos: [37.3, 14.8]
    knows: [B104, A112, A101, A102, A103, A106, A108, B101, B103, B106, B107, B108, C101, C102, C105, C106]
  - id: F1_npc4
    name: Nurse Kowalski
    role: nurse
    pos: [37.3, 12.17]
    yaw: 90.0
    knows: [B104, A112, A101, A102, A103, A105, A107, A110, B101, B103, B105, B106, B107, B108, C101, C105]
  - id: F1_npc5
    name: Milo
    role: patient
    pos: [15.2, -10.34]
    yaw: 90.0
    knows: [A101, A108, C102, C103]
  - id: F1_npc6
    name: Ada
    role: patient
    pos: [45.53, 1.2]
    knows: [A108, A110, C102, C104]
staff: {Dr. Olsen: B104, Dr. Quinn: A112}
start: {floor: 1, x: 8.62, y: 1.2, yaw: 180.0}
