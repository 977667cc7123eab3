# expect: neither a call atom nor one linear relation
# line: 13
road: {type: straight, lanes: 2, length: 500.0}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego:
    heading_intervals_deg: [[0, 0], [-10, 10]]
  other:
    heading_intervals_deg: [[0, 0]]
scenes:
  - name: drive
    all:
      - 0 <= ego.x <= 10  # <-
