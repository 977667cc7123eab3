# Overtaking (Fig. 1 of the paper): ego follows other in the right lane, pulls out, passes it in the
# left lane, cuts back in, and leads in the right lane. Table 2: intervals [0,0] and [-10,10] deg,
# N = 20 slices of 2 s. Vehicle model of section 6 (the VehicleParams defaults).
description: ego overtakes a slower vehicle on a two-lane road
road:
  type: straight
  lanes: 2
  lane_width: 3.0
  length: 1500.0
time:
  slice_duration: 2.0
  slices: 20
actors:
  ego:
    heading_intervals_deg: [[0, 0], [-10, 10]]
    initial: {heading_deg: 0}
  other:
    heading_intervals_deg: [[0, 0], [-10, 10]]
quantities:
  # Free road between ego's front and other's rear [m], e.g. --grid gap@0=0:60:10
  gap: other.rear - ego.front
constraints:
  # Translation anchoring: the scenario starts near the beginning of the road.
  - ego.x@0 == 20
always:
  - speed(other, 8, 25)
  - speed(ego, 5, 33)
scenes:
  - name: follow
    all:
      - in_lane(ego, right)
      - in_lane(other, right)
      - headway(ego, other, 1.0)
  - name: pull_out
    all:
      - in_lane(other, right)
      - ahead_of(other, ego, 0)
  - name: pass
    all:
      - in_lane(ego, left)
      - in_lane(other, right)
  - name: cut_in
    all:
      - in_lane(other, right)
      - ahead_of(ego, other, 0)
  - name: lead
    all:
      - in_lane(ego, right)
      - in_lane(other, right)
      - ahead_of(ego, other, 5)
