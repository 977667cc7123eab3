# expect: static obstacle: unknown lane or region 'bay9'
# line: 10
road: {type: parking, lanes: 2, length: 120.0}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego:
    heading_intervals_deg: [[0, 0]]
  other:
    static:
      region: bay9  # <-
scenes:
  - name: drive
    all:
      - stopped(ego)
