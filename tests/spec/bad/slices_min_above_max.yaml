# expect: min (8) must not exceed max (4)
# line: 6
road: {type: straight, lanes: 2, length: 500.0}
time:
  slice_duration: 2.0
  slices: {min: 8, max: 4}  # <-
actors:
  ego:
    heading_intervals_deg: [[0, 0], [-10, 10]]
  other:
    heading_intervals_deg: [[0, 0]]
scenes:
  - name: follow
    all:
      - in_lane(ego, right)
      - ego.rear - other.front >= 0
