# expect: must lie strictly between 0 and 90 deg
# line: 9
road: {type: straight, lanes: 2, length: 500.0}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego:
    heading_intervals_deg: [[0, 0]]
    params:
      max_steering_deg: 90  # <-
  other:
    heading_intervals_deg: [[0, 0]]
scenes:
  - name: follow
    all:
      - in_lane(ego, right)
      - ego.rear - other.front >= 0
