# expect: this crossing road has
# line: 13
road: {type: crossing, lanes: 1}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego:
    heading_intervals_deg: [[0, 0], [-10, 10]]
  other:
    heading_intervals_deg: [[0, 0]]
scenes:
  - name: drive
    all:
      - in_region(ego, right)  # <-
