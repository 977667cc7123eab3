# Right turn through a crossing (Fig. 4a of the paper): ego approaches from the west in its lane and
# turns right into the southbound lane, behind a vehicle that crosses from the north and leaves south.
# Table 2: intervals [0,0], [0,-45], [-45,-90], [-90,-90] deg, N = 8 slices of 3 s. Fig. 5: 3 m
# lanes, corner radius 6 m.
description: ego turns right and follows a vehicle that went straight through
road:
  type: crossing
  lanes: 1
  lane_width: 3.0
  corner_radius: 6.0
  arm_length: 60.0
time:
  slice_duration: 3.0
  slices: 8
actors:
  ego:
    heading_intervals_deg: [[0, 0], [-45, 0], [-90, -45], [-90, -90]]
    initial: {heading_deg: 0}
  other:
    heading_intervals_deg: [[-90, -90]]
    initial: {heading_deg: -90}
always:
  - speed(ego, 0, 14)
  - speed(other, 3, 14)
scenes:
  - name: approach
    all:
      - in_lane(ego, west_in)
      - in_lane(other, north_in)
  - name: yield
    all:
      - in_lane(ego, west_in)
      - in_region(other, vertical)
  - name: turn
    all:
      - in_lane(other, south_out)
      - ahead_of(other, ego, 0, -y)
  - name: follow
    all:
      - in_lane(ego, south_out)
      - in_lane(other, south_out)
      - ahead_of(other, ego, 5, -y)
