# expect: must be a number, got the boolean true
# line: 6
# YAML 1.1 reads yes as a boolean
road: {type: straight, lanes: 2, length: 500.0}
time:
  slice_duration: yes  # <-
  slices: 4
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
