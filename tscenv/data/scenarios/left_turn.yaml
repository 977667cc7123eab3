# Left turn through a crossing (Fig. 4b of the paper): ego approaches from the west in its lane,
# waits for the oncoming vehicle to clear the crossing, turns left through it and leaves north.
# Table 2: intervals [0,0], [0,45], [45,90], [90,90] deg, N = 8 slices of 3 s. Fig. 5: 3 m lanes,
# corner radius 6 m.
description: ego turns left across the path of an oncoming vehicle
road:
  type: crossing
  lanes: 1
  lane_width: 3.0
  corner_radius: 6.0
  arm_length: 100.0
time:
  slice_duration: 3.0
  slices: 8
actors:
  ego:
    heading_intervals_deg: [[0, 0], [0, 45], [45, 90], [90, 90]]
    initial: {heading_deg: 0}
  other:
    heading_intervals_deg: [[180, 180]]
    initial: {heading_deg: 180}
always:
  - speed(ego, 0, 14)
  - speed(other, 3, 14)
scenes:
  - name: approach
    all:
      - in_lane(ego, west_in)
      - in_lane(other, east_in)
  - name: yield
    all:
      - in_lane(ego, west_in)
      - in_region(other, horizontal)
  - name: turn
    all:
      - in_region(other, west_out)
      - ego.x - other.x >= 10
  - name: leave
    all:
      - in_lane(ego, north_out)
