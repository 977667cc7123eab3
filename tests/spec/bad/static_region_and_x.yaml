# expect: give either region or x and y, not both
# line: 9
road: {type: parking, lanes: 2, length: 120.0}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego:
    heading_intervals_deg: [[0, 0]]
  other:
    static: {region: bay2, x: 10.0}  # <-
scenes:
  - name: drive
    all:
      - stopped(ego)
