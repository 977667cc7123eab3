# expect: unknown actor 'lead'
# line: 9
road: {type: straight, lanes: 2, lane_width: 3.0, length: 500.0}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego: {heading_intervals_deg: [[0, 0]]}
  other: {heading_intervals_deg: [[0, 0]]}
quantities:
  gap: lead.rear - ego.front
scenes:
  - {name: a, all: ["in_lane(ego, right)"]}
