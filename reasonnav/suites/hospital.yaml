# The hospital suite: 14 tasks with different start and goal locations, as in the paper's
# simulation experiments (Sec. 4, Table 2). Start yaw in degrees CCW from East.
name: hospital
tasks:
  - {id: h01, world: hospital, goal: "3027", start: {floor: 3, x: 2.5, y: 1.2, yaw: 0}}
  - {id: h02, world: hospital, goal: "3012", start: {floor: 3, x: 44.0, y: 1.2, yaw: 180}}
  - {id: h03, world: hospital, goal: "3037", start: {floor: 3, x: 19.2, y: 20.0, yaw: -90}}
  - {id: h04, world: hospital, goal: "3003", start: {floor: 3, x: 63.2, y: -20.0, yaw: 90}}
  - {id: h05, world: hospital, goal: "3022", start: {floor: 3, x: 87.2, y: 15.0, yaw: -90}}
  - {id: h06, world: hospital, goal: "3015", start: {floor: 3, x: 70.0, y: 1.2, yaw: 180}}
  - {id: h07, world: hospital, goal: "3031", start: {floor: 3, x: 10.0, y: 1.2, yaw: 0}}
  - {id: h08, world: hospital, goal: "3019", start: {floor: 3, x: 63.2, y: -10.0, yaw: 90}}
  - {id: h09, world: hospital, goal: "3040", start: {floor: 3, x: 28.0, y: 1.2, yaw: 0}}
  - {id: h10, world: hospital, goal: "3006", start: {floor: 3, x: 80.0, y: 1.2, yaw: 180}}
  - {id: h11, world: hospital, goal: "3024", start: {floor: 3, x: 19.2, y: 30.0, yaw: -90}}
  - {id: h12, world: hospital, goal: "3034", start: {floor: 3, x: 52.0, y: 1.2, yaw: 0}}
  - {id: h13, world: hospital, goal: "3009", start: {floor: 3, x: 87.2, y: 22.0, yaw: -90}}
  - {id: h14, world: hospital, goal: "Dr. Lee", start: {floor: 3, x: 2.5, y: 1.2, yaw: 0}}
