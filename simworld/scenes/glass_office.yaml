# An office like the visual-SLAM experiment of the map-labeling paper (Sec. VI): an open office
# area, a lobby, a kitchen, and glass-walled meeting rooms the robot looks into through the
# glass and their doors but never enters.
name: glass_office
description: office area, lobby, kitchen and two glass-walled meeting rooms (never entered)
wall_thickness: 0.12
wall_height: 2.7
seed: 3
rooms:
  - {name: office_area, category: office, polygon: [[8, 6], [24, 6], [24, 18], [8, 18]]}
  - {name: lobby, category: lobby, polygon: [[0, 0], [8, 0], [8, 18], [0, 18]]}
  - {name: meeting_1, category: meeting_room, polygon: [[8, 0], [13, 0], [13, 6], [8, 6]],
     enterable: false, glass: true}
  - {name: meeting_2, category: meeting_room, polygon: [[13, 0], [18, 0], [18, 6], [13, 6]],
     enterable: false, glass: true}
  - {name: kitchen, category: kitchen, polygon: [[18, 0], [24, 0], [24, 6], [18, 6]]}
doors:
  - {between: [lobby, office_area], at: [8.0, 12.0], width: 1.6}
  - {between: [meeting_1, office_area], at: [10.5, 6.0], width: 1.0}
  - {between: [meeting_2, office_area], at: [15.5, 6.0], width: 1.0}
  - {between: [kitchen, office_area], at: [21.0, 6.0], width: 1.0}
windows:
  - {at: [16.0, 18.0], width: 4.0}
  - {at: [24.0, 12.0], width: 4.0}
  - {at: [0.0, 9.0], width: 3.0}
furniture:
  - {kind: desk, center: [12.0, 10.5], size: [1.6, 0.8], height: 0.75}
  - {kind: desk, center: [12.0, 14.5], size: [1.6, 0.8], height: 0.75}
  - {kind: desk, center: [16.0, 10.5], size: [1.6, 0.8], height: 0.75}
  - {kind: desk, center: [16.0, 14.5], size: [1.6, 0.8], height: 0.75}
  - {kind: desk, center: [20.0, 10.5], size: [1.6, 0.8], height: 0.75}
  - {kind: desk, center: [20.0, 14.5], size: [1.6, 0.8], height: 0.75}
  - {kind: meeting_table, center: [10.5, 2.5], size: [2.4, 1.1], height: 0.75}
  - {kind: meeting_table, center: [15.5, 2.5], size: [2.4, 1.1], height: 0.75}
