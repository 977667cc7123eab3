# expect: missing key 'time'
# line: 3
road: {type: straight}  # <-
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
