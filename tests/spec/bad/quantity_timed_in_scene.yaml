# expect: gap@... in 'gap@0 >= 2': scenes hold over whole slices
# line: 11
road: {type: straight, lanes: 2, lane_width: 3.0, length: 500.0}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego: {heading_intervals_deg: [[0, 0]]}
  other: {heading_intervals_deg: [[0, 0]]}
quantities:
  gap: other.rear - ego.front
scenes:
  - {name: a, all: [gap@0 >= 2]}
