# A small apartment with every home category: corridor, living room, kitchen, dining room,
# two bedrooms, bathroom and an office.
name: apartment
description: two-bedroom apartment with a study
seed: 11
rooms:
  - {name: corridor, category: corridor, polygon: [[0, 4], [12, 4], [12, 5.4], [0, 5.4]]}
  - {name: living_room, category: living_room, polygon: [[0, 0], [5, 0], [5, 4], [0, 4]]}
  - {name: dining_room, category: dining_room, polygon: [[5, 0], [8.5, 0], [8.5, 4], [5, 4]]}
  - {name: kitchen, category: kitchen, polygon: [[8.5, 0], [12, 0], [12, 4], [8.5, 4]]}
  - {name: bedroom_1, category: bedroom, polygon: [[0, 5.4], [4, 5.4], [4, 9.4], [0, 9.4]]}
  - {name: bathroom, category: bathroom, polygon: [[4, 5.4], [6.4, 5.4], [6.4, 9.4], [4, 9.4]]}
  - {name: bedroom_2, category: bedroom, polygon: [[6.4, 5.4], [9.6, 5.4], [9.6, 9.4], [6.4, 9.4]]}
  - {name: study, category: office, polygon: [[9.6, 5.4], [12, 5.4], [12, 9.4], [9.6, 9.4]]}
doors:
  - {between: [living_room, corridor], at: [2.5, 4.0]}
  - {between: [living_room, dining_room], at: [5.0, 1.6], width: 1.4}
  - {between: [dining_room, kitchen], at: [8.5, 2.0]}
  - {between: [kitchen, corridor], at: [10.2, 4.0]}
  - {between: [bedroom_1, corridor], at: [2.0, 5.4]}
  - {between: [bathroom, corridor], at: [5.2, 5.4], width: 0.8}
  - {between: [bedroom_2, corridor], at: [8.0, 5.4]}
  - {between: [study, corridor], at: [10.8, 5.4]}
windows:
  - {at: [2.5, 0.0], width: 1.8}
  - {at: [10.2, 0.0], width: 1.2}
  - {at: [2.0, 9.4], width: 1.4}
  - {at: [8.0, 9.4], width: 1.4}
  - {at: [10.8, 9.4], width: 1.0}
