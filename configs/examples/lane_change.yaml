# Lane change behind a slower car: ego follows other in the right lane, changes to the left lane
# while other keeps to the right, and ends up driving beside or past it in the left lane.
name: lane_change
description: ego leaves the right lane behind a slower vehicle
road:
  type: straight
  lanes: 2
  lane_width: 3.5
  length: 400.0
time:
  slice_duration: 2.0
  slices: {min: 3, max: 6}
actors:
  ego:
    heading_intervals_deg: [[0, 0], [-10, 10]]
    initial: {heading_deg: 0, speed: [15, 20]}
  other:
    params: {v_max: 20.0}
    heading_intervals_deg: [[0, 0]]
    initial: {heading_deg: 0}
constraints:
  - ego.x@0 == 10
always:
  - speed(other, 8, 12)
scenes:
  - name: follow
    all:
      - in_lane(ego, right)
      - in_lane(other, right)
      - headway(ego, other, 1.0)
  - name: change
    all:
      - in_lane(other, right)
      - ahead_of(other, ego, 0)
  - name: beside
    all:
      - in_lane(ego, left)
      - in_lane(other, right)
