# expect: missing key 'actors'
# line: 3
road: {type: straight, lanes: 2, length: 500.0}  # <-
time: {slice_duration: 2.0, slices: 4}
scenes:
  - name: follow
    all:
      - in_lane(ego, right)
      - ego.rear - other.front >= 0
