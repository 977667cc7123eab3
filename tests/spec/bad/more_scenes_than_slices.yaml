# expect: allows at most 1 slices, fewer than the 2 scenes
# line: 4
road: {type: straight, lanes: 2, length: 500.0}
time: {slice_duration: 2.0, slices: 1}
actors:
  ego: {heading_intervals_deg: [[0, 0]]}
scenes:
  - {name: a, all: ["in_lane(ego, right)"]}
  - {name: b, all: ["in_lane(ego, right)"]}
