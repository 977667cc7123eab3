# expect: gap in 'gap >= 2' needs a time: gap@0
# line: 11
road: {type: straight, lanes: 2, lane_width: 3.0, length: 500.0}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego: {heading_intervals_deg: [[0, 0]]}
  other: {heading_intervals_deg: [[0, 0]]}
quantities:
  gap: other.rear - ego.front
constraints:
  - gap >= 2
scenes:
  - {name: a, all: ["in_lane(ego, right)"]}
