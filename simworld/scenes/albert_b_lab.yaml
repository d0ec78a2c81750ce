# A lab floor like the Albert-B data set (map-labeling paper, Sec. VI): about 25 x 15 m,
# labs on both sides of a long corridor and a printer (copy) room.
name: albert_b_lab
description: labs, a corridor and a printer room along it
wall_thickness: 0.15
wall_height: 2.8
seed: 7
rooms:
  - {name: corridor, category: corridor, polygon: [[0, 6.5], [25, 6.5], [25, 8.5], [0, 8.5]]}
  - {name: lab_1, category: lab, polygon: [[0, 0], [8, 0], [8, 6.5], [0, 6.5]]}
  - {name: lab_2, category: lab, polygon: [[8, 0], [16, 0], [16, 6.5], [8, 6.5]]}
  - {name: printer_room, category: printer_room, polygon: [[16, 0], [19.5, 0], [19.5, 6.5], [16, 6.5]]}
  - {name: lab_3, category: lab, polygon: [[19.5, 0], [25, 0], [25, 6.5], [19.5, 6.5]]}
  - {name: lab_4, category: lab, polygon: [[0, 8.5], [10, 8.5], [10, 15], [0, 15]]}
  - {name: lab_5, category: lab, polygon: [[10, 8.5], [18, 8.5], [18, 15], [10, 15]]}
  - {name: lab_6, category: lab, polygon: [[18, 8.5], [25, 8.5], [25, 15], [18, 15]]}
doors:
  - {between: [lab_1, corridor], at: [5.5, 6.5], width: 1.0}
  - {between: [lab_2, corridor], at: [10.5, 6.5], width: 1.0}
  - {between: [printer_room, corridor], at: [17.75, 6.5], width: 1.0}
  - {between: [lab_3, corridor], at: [22.0, 6.5], width: 1.0}
  - {between: [lab_4, corridor], at: [3.0, 8.5], width: 1.0}
  - {between: [lab_5, corridor], at: [14.0, 8.5], width: 1.0}
  - {between: [lab_6, corridor], at: [21.0, 8.5], width: 1.0}
  - {between: [lab_1, lab_2], at: [8.0, 2.0], width: 1.0}
windows:
  - {at: [4.0, 0.0], width: 2.0}
  - {at: [12.0, 0.0], width: 2.0}
  - {at: [22.0, 0.0], width: 2.0}
  - {at: [5.0, 15.0], width: 2.0}
  - {at: [14.0, 15.0], width: 2.0}
  - {at: [21.5, 15.0], width: 2.0}
furniture:
  - {kind: bench, center: [4.0, 3.2], size: [3.0, 0.9], height: 0.9}
  - {kind: bench, center: [12.0, 3.2], size: [3.0, 0.9], height: 0.9}
  - {kind: bench, center: [5.0, 12.0], size: [3.0, 0.9], height: 0.9}
  - {kind: bench, center: [14.0, 12.0], size: [3.0, 0.9], height: 0.9}
