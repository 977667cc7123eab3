# expect: write it with one, e.g. 5.0e+2
# line: 6
# YAML 1.1 reads 5e2 (no decimal point, no sign) as text
road:
  type: straight
  length: 5e2  # <-
time: {slice_duration: 2.0, slices: 4}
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
