# expect: not valid YAML
# line: 9
# an unclosed [ on line 8: the parser notices at the next key
road: {type: straight, lanes: 2, length: 500.0}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego:
    heading_intervals_deg: [[0, 0]
scenes:  # <-
  - name: follow
    all:
      - in_lane(ego, right)
      - ego.rear - other.front >= 0
