# expect: unknown key 'headings'; allowed: heading_intervals_deg
# line: 8
road: {type: straight, lanes: 2, length: 500.0}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego:
    heading_intervals_deg: [[0, 0]]
    headings: [[0, 0]]  # <-
  other:
    heading_intervals_deg: [[0, 0]]
scenes:
  - name: follow
    all:
      - in_lane(ego, right)
      - ego.rear - other.front >= 0
