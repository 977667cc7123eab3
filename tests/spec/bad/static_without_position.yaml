# expect: a static obstacle needs x and y
# line: 9
road: {type: parking, lanes: 2, length: 120.0}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego:
    heading_intervals_deg: [[0, 0]]
  other:
    static: {x: 10.0}  # <-
scenes:
  - name: drive
    all:
      - stopped(ego)
