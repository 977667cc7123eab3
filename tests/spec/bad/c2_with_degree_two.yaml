# expect: C2 needs degree >= 3
# line: 5
road: {type: straight, lanes: 2, length: 500.0}
time: {slice_duration: 2.0, slices: 4}
encoding: {degree: 2, continuity: C2}  # <-
actors:
  ego:
    heading_intervals_deg: [[0, 0], [-10, 10]]
scenes:
  - name: drive
    all:
      - in_lane(ego, right)
