# expect: is the strongest braking and must be negative
# line: 9
road: {type: straight, lanes: 2, length: 500.0}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego:
    heading_intervals_deg: [[0, 0]]
    params:
      a_min: 0.0  # <-
  other:
    heading_intervals_deg: [[0, 0]]
scenes:
  - name: follow
    all:
      - in_lane(ego, right)
      - ego.rear - other.front >= 0
