# The ReasonNav paper's simulated hospital (appendix: 'Door Numbering, Signs and NPC Placement'),
# re-drawn as a floor plan: floor level 3, rooms 3001-3041 in seven functional zones, four
# directional signs at key junctions, 11 NPCs (doctors, nurses, patients), posters as distractors,
# and a staff directory. Coordinates in metres (x East, y North); angles in degrees CCW from East.
#
#   Corridors (2.4 m wide):   Main  x 0-88.4 along y 0-2.4 (east-west spine, 88 m)
#                             North wing x 18-20.4, y 2.4-33.4   (consultation)
#                             South wing x 62-64.4, y -28-0      (examination)
#                             East wing  x 86-88.4, y 2.4-24.2   (support, stairs)
#   Numbering:  Reception 3001-3004  Main west, odd north / even south, ascending east
#               Consultation 3005-3016  North wing, odd west / even east, ascending north
#               Waiting 3017-3020  Main north, ascending east; Public service 3021-3024 Main south
#               Examination 3025-3034  South wing: down the west side, back up the east side
#               Support 3035-3039  East wing, odd west / even east; Stairs 3040-3041 at its end
name: hospital
description: The paper's simulated hospital, floor 3 - rooms 3001-3041 in seven zones, 4 signs, 11 NPCs.
wall_height: 3.0
wall_thickness: 0.2
floor_height: 4.0
floors:
  - level: 3
    corridors:
      - {id: main, rect: [0.0, 0.0, 88.4, 2.4]}
      - {id: north_wing, rect: [18.0, 2.4, 20.4, 33.4]}
      - {id: south_wing, rect: [62.0, -28.0, 64.4, 0.0]}
      - {id: east_wing, rect: [86.0, 2.4, 88.4, 24.2]}
    rooms:
      # reception
      - {number: "3001", rect: [0.0, 2.6, 5.8, 7.6], door: {wall: south, offset: 3.4, width: 1.2}, zone: reception, kind: reception, label_side: right}
      - {number: "3002", rect: [0.0, -5.2, 5.8, -0.2], door: {wall: north, offset: 3.4, width: 1.0}, zone: reception, kind: office, label_side: left}
      - {number: "3003", rect: [6.0, 2.6, 11.8, 7.6], door: {wall: south, offset: 2.9, width: 1.0}, zone: reception, kind: office, label_side: right}
      - {number: "3004", rect: [6.0, -5.2, 11.8, -0.2], door: {wall: north, offset: 2.9, width: 1.0}, zone: reception, kind: office, label_side: left}
      # consultation
      - {number: "3005", rect: [13.0, 2.6, 17.8, 7.4], door: {wall: east, offset: 2.4, width: 1.0}, zone: consultation, kind: office, label_side: right, occupant: Dr. Nguyen}
      - {number: "3006", rect: [20.6, 2.6, 25.4, 7.4], door: {wall: west, offset: 2.4, width: 1.0}, zone: consultation, kind: office, label_side: left}
      - {number: "3007", rect: [13.0, 7.6, 17.8, 12.4], door: {wall: east, offset: 2.4, width: 1.0}, zone: consultation, kind: office, label_side: right, occupant: Dr. Ahmed}
      - {number: "3008", rect: [20.6, 7.6, 25.4, 12.4], door: {wall: west, offset: 2.4, width: 1.0}, zone: consultation, kind: office, label_side: left}
      - {number: "3009", rect: [13.0, 12.6, 17.8, 17.4], door: {wall: east, offset: 2.4, width: 1.0}, zone: consultation, kind: office, label_side: right, occupant: Dr. Patel}
      - {number: "3010", rect: [20.6, 12.6, 25.4, 17.4], door: {wall: west, offset: 2.4, width: 1.0}, zone: consultation, kind: office, label_side: left}
      - {number: "3011", rect: [13.0, 17.6, 17.8, 22.4], door: {wall: east, offset: 2.4, width: 1.0}, zone: consultation, kind: office, label_side: right}
      - {number: "3012", rect: [20.6, 17.6, 25.4, 22.4], door: {wall: west, offset: 2.4, width: 1.0}, zone: consultation, kind: office, label_side: left, occupant: Dr. Cohen}
      - {number: "3013", rect: [13.0, 22.6, 17.8, 27.4], door: {wall: east, offset: 2.4, width: 1.0}, zone: consultation, kind: office, label_side: right}
      - {number: "3014", rect: [20.6, 22.6, 25.4, 27.4], door: {wall: west, offset: 2.4, width: 1.0}, zone: consultation, kind: office, label_side: left, occupant: Dr. Garcia}
      - {number: "3015", rect: [13.0, 27.6, 17.8, 32.4], door: {wall: east, offset: 2.4, width: 1.0}, zone: consultation, kind: office, label_side: right}
      - {number: "3016", rect: [20.6, 27.6, 25.4, 32.4], door: {wall: west, offset: 2.4, width: 1.0}, zone: consultation, kind: office, label_side: left, occupant: Dr. Rossi}
      # waiting
      - {number: "3017", rect: [27.0, 2.6, 33.0, 7.6], door: {wall: south, offset: 3.0, width: 1.4}, zone: waiting, kind: waiting, label_side: right}
      - {number: "3018", rect: [33.2, 2.6, 39.2, 7.6], door: {wall: south, offset: 3.0, width: 1.4}, zone: waiting, kind: waiting, label_side: right}
      - {number: "3019", rect: [39.4, 2.6, 45.4, 7.6], door: {wall: south, offset: 3.0, width: 1.4}, zone: waiting, kind: waiting, label_side: right}
      - {number: "3020", rect: [45.6, 2.6, 51.6, 7.6], door: {wall: south, offset: 3.0, width: 1.4}, zone: waiting, kind: waiting, label_side: right}
      # public service
      - {number: "3021", rect: [22.0, -5.2, 28.0, -0.2], door: {wall: north, offset: 3.0, width: 1.4}, zone: public service, kind: pharmacy, label_side: right}
      - {number: "3022", rect: [28.2, -5.2, 34.2, -0.2], door: {wall: north, offset: 3.0, width: 1.4}, zone: public service, kind: cafeteria, label_side: right}
      - {number: "3023", rect: [34.4, -5.2, 40.4, -0.2], door: {wall: north, offset: 3.0, width: 1.4}, zone: public service, kind: restroom, label_side: right}
      - {number: "3024", rect: [40.6, -5.2, 46.6, -0.2], door: {wall: north, offset: 3.0, width: 1.4}, zone: public service, kind: chapel, label_side: right}
      # examination
      - {number: "3025", rect: [57.0, -5.2, 61.8, -0.2], door: {wall: east, offset: 2.5, width: 1.0}, zone: examination, kind: examination, label_side: left}
      - {number: "3026", rect: [57.0, -10.4, 61.8, -5.4], door: {wall: east, offset: 2.5, width: 1.0}, zone: examination, kind: examination, label_side: left}
      - {number: "3027", rect: [57.0, -15.6, 61.8, -10.6], door: {wall: east, offset: 2.5, width: 1.0}, zone: examination, kind: office, label_side: left, occupant: Dr. Lee}
      - {number: "3028", rect: [57.0, -20.8, 61.8, -15.8], door: {wall: east, offset: 2.5, width: 1.0}, zone: examination, kind: patient, label_side: left}
      - {number: "3029", rect: [57.0, -26.0, 61.8, -21.0], door: {wall: east, offset: 2.5, width: 1.0}, zone: examination, kind: patient, label_side: left}
      - {number: "3030", rect: [64.6, -26.0, 69.4, -21.0], door: {wall: west, offset: 2.5, width: 1.0}, zone: examination, kind: patient, label_side: right}
      - {number: "3031", rect: [64.6, -20.8, 69.4, -15.8], door: {wall: west, offset: 2.5, width: 1.0}, zone: examination, kind: patient, label_side: right}
      - {number: "3032", rect: [64.6, -15.6, 69.4, -10.6], door: {wall: west, offset: 2.5, width: 1.0}, zone: examination, kind: examination, label_side: right}
      - {number: "3033", rect: [64.6, -10.4, 69.4, -5.4], door: {wall: west, offset: 2.5, width: 1.0}, zone: examination, kind: examination, label_side: right}
      - {number: "3034", rect: [64.6, -5.2, 69.4, -0.2], door: {wall: west, offset: 2.5, width: 1.0}, zone: examination, kind: examination, label_side: right}
      # support
      - {number: "3035", rect: [81.0, 2.6, 85.8, 7.6], door: {wall: east, offset: 2.5, width: 1.2}, zone: support, kind: operation, label_side: right}
      - {number: "3036", rect: [88.6, 2.6, 93.4, 7.6], door: {wall: west, offset: 2.5, width: 1.0}, zone: support, kind: storage, label_side: left}
      - {number: "3037", rect: [81.0, 7.8, 85.8, 12.8], door: {wall: east, offset: 2.5, width: 1.2}, zone: support, kind: operation, label_side: right}
      - {number: "3038", rect: [88.6, 7.8, 93.4, 12.8], door: {wall: west, offset: 2.5, width: 1.0}, zone: support, kind: laboratory, label_side: left}
      - {number: "3039", rect: [81.0, 13.0, 85.8, 18.0], door: {wall: east, offset: 2.5, width: 1.0}, zone: support, kind: storage, label_side: right}
      # stairs
      - {number: "3040", rect: [81.0, 18.2, 85.8, 23.2], door: {wall: east, offset: 2.5, width: 1.2}, zone: stairs, kind: stairs, label_side: right}
      - {number: "3041", rect: [85.4, 24.4, 89.0, 28.4], door: {wall: south, offset: 1.8, width: 1.2}, zone: stairs, kind: stairs, label_side: right}
    signs:
      # Arrows are as seen by a viewer facing the sign: forward = away through the sign,
      # backwards = behind the viewer, left/right = the viewer's left and right.
      # S1: lobby, on the main corridor's north wall; face south, so the viewer looks north
      # (left = west, right = east).
      - id: S1
        pos: [12.4, 2.25]
        facing: -90.0
        rows:
          - {arrow: left, text: "3001-3004 Reception"}
          - {arrow: right, text: "3005-3016 Consultation"}
          - {arrow: right, text: "3017-3024 Waiting, Public service"}
          - {arrow: right, text: "3025-3041 Exam, Support, Stairs"}
      # S2: the T where the north wing meets the main corridor, on the south wall opposite the wing;
      # face north, so the viewer (coming down the wing) looks south: left = east, right = west,
      # backwards = north (up the wing).
      - id: S2
        pos: [19.2, 0.15]
        facing: 90.0
        rows:
          - {arrow: backwards, text: "3005-3016 Consultation"}
          - {arrow: right, text: "3001-3004 Reception"}
          - {arrow: left, text: "3017-3024 Waiting, Public service"}
          - {arrow: left, text: "3025-3041 Exam, Support, Stairs"}
      # S3: the T where the south wing meets the main corridor, on the north wall opposite the wing;
      # face south, so the viewer looks north: left = west, right = east, backwards = south.
      - id: S3
        pos: [63.2, 2.25]
        facing: -90.0
        rows:
          - {arrow: backwards, text: "3025-3034 Examination"}
          - {arrow: right, text: "3035-3041 Support, Stairs"}
          - {arrow: left, text: "3017-3024 Waiting, Public service"}
          - {arrow: left, text: "3005-3016 Consultation"}
          - {arrow: left, text: "3001-3004 Reception"}
      # S4: the main corridor's east end wall, where the east wing turns north; face west, so the
      # viewer looks east: left = north (up the east wing), backwards = west (back along main).
      - id: S4
        pos: [88.25, 1.2]
        facing: 180.0
        rows:
          - {arrow: left, text: "3035-3039 Support"}
          - {arrow: left, text: "3040-3041 Stairs"}
          - {arrow: backwards, text: "3001-3034"}
    posters:
      # Distractors whose text looks like ranges or room numbers.
      - {id: P1, pos: [15.5, 0.15], facing: 90.0, text: "Flu clinic 3-5 pm"}
      - {id: P2, pos: [56.0, 2.25], facing: -90.0, text: "Room 12 closed"}
      - {id: P3, pos: [62.15, -27.0], facing: 0.0, text: "Visiting hours 10-20"}
      - {id: P4, pos: [86.15, 20.5], facing: 0.0, text: "Blood drive 3030 Main St"}
      - {id: P5, pos: [74.0, 0.15], facing: 90.0, text: "Call 3000 for help"}
    npcs:
      # Doctors know their own and the other doctors' offices; nurses know the doctors' offices and
      # every zone; patients know the waiting and public service areas.
      - id: doctor_lee
        name: Dr. Lee
        role: doctor
        pos: [63.2, -12.0]
        yaw: 90.0
        knows: ["3027", "3005", "3007", "3009", "3012", "3014", "3016"]
      - id: doctor_patel
        name: Dr. Patel
        role: doctor
        pos: [19.2, 14.0]
        yaw: -90.0
        knows: ["3009", "3005", "3007", "3012", "3014", "3016", "3027"]
      - id: doctor_garcia
        name: Dr. Garcia
        role: doctor
        pos: [40.0, 1.2]
        yaw: 180.0
        knows: ["3014", "3009", "3012", "3016", "3027"]
      - id: nurse_kim
        name: Nurse Kim
        role: nurse
        pos: [9.0, 1.2]
        yaw: 180.0
        knows: ["3001", "3002", "3003", "3004", "3005", "3006", "3007", "3008", "3009", "3010", "3011", "3012",
                "3013", "3014", "3015", "3016", "3017", "3018", "3019", "3020", "3021", "3022", "3023", "3024",
                "3027"]
      - id: nurse_okafor
        name: Nurse Okafor
        role: nurse
        pos: [63.2, -22.0]
        yaw: 90.0
        knows: ["3025", "3026", "3027", "3028", "3029", "3030", "3031", "3032", "3033", "3034", "3005", "3007",
                "3009", "3012", "3014", "3016", "3035", "3037"]
      - id: nurse_silva
        name: Nurse Silva
        role: nurse
        pos: [87.2, 12.0]
        yaw: -90.0
        knows: ["3035", "3036", "3037", "3038", "3039", "3040", "3041", "3025", "3027", "3030", "3034", "3009",
                "3014"]
      - id: nurse_brown
        name: Nurse Brown
        role: nurse
        pos: [19.2, 26.0]
        yaw: -90.0
        knows: ["3005", "3006", "3007", "3008", "3009", "3010", "3011", "3012", "3013", "3014", "3015", "3016",
                "3001", "3003", "3017", "3021", "3027"]
      - id: patient_ada
        name: Ada
        role: patient
        pos: [30.0, 1.0]
        yaw: 90.0
        knows: ["3017", "3018", "3019", "3020", "3021", "3022"]
      - id: patient_ben
        name: Ben
        role: patient
        pos: [48.0, 1.4]
        yaw: 0.0
        knows: ["3019", "3020", "3023", "3024"]
      - id: patient_carla
        name: Carla
        role: patient
        pos: [75.0, 1.2]
        yaw: 180.0
        knows: ["3017", "3020", "3021", "3024"]
      - id: patient_dev
        name: Dev
        role: patient
        pos: [63.2, -4.0]
        yaw: 90.0
        knows: ["3017", "3018", "3021", "3023"]
staff:
  Dr. Lee: "3027"
  Dr. Nguyen: "3005"
  Dr. Ahmed: "3007"
  Dr. Patel: "3009"
  Dr. Cohen: "3012"
  Dr. Garcia: "3014"
  Dr. Rossi: "3016"
start: {floor: 3, x: 2.5, y: 1.2, yaw: 0.0}
