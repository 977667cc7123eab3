# Parallel parking (Fig. 4c of the paper): ego drives away from a standstill in the right lane,
# approaches the free bay ahead of a parked vehicle, halts beyond it, reverses into the bay and
# stops there. Table 2: intervals [0,0], [-15,15], [15,15], [0,30] deg, N = 8 slices of 3 s.
# The parked vehicle `other` is a static obstacle standing in bay 2; the free bay is bay 3.
description: ego parks backwards into the free bay in front of a parked vehicle
road:
  type: parking
  lanes: 2
  lane_width: 3.0
  length: 120.0
  bays: 6
  bay_length: 7.0
  bay_width: 2.5
  bays_start: 20.0
time:
  slice_duration: 3.0
  slices: 8
actors:
  ego:
    heading_intervals_deg: [[0, 0], [-15, 15], [15, 15], [0, 30]]
    initial: {heading_deg: 0, speed: 0}
    reverse: true
  other:
    static: {region: bay2}
scenes:
  - name: driveaway
    all:
      - in_lane(ego, right)
  - name: approach
    all:
      - in_lane(ego, right)
      - ego.rear - other.front >= 0
  - name: halt
    all:
      - stopped(ego)
      - in_lane(ego, right)
  - name: reverse
    all:
      - reversing(ego)
      - ego.rear - other.front >= 0
  - name: park
    all:
      - stopped(ego)
      - in_region(ego, bay3)
