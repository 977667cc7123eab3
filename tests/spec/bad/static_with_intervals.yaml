# expect: a static obstacle takes no heading_intervals_deg
# line: 10
road: {type: parking, lanes: 2, length: 120.0}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego:
    heading_intervals_deg: [[0, 0]]
  other:
    static: {region: bay2}
    heading_intervals_deg: [[0, 0]]  # <-
scenes:
  - name: drive
    all:
      - stopped(ego)
