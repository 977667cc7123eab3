# Overtaking on a two-lane country road with oncoming traffic: ego follows a slower car in the
# right lane, pulls out into the oncoming lane, passes, and cuts back in before it meets the
# oncoming car, which keeps to its own (left) lane at constant heading 180 deg. Three vehicles:
# a pass must fit between the slow car and the oncoming one, which is rare for random parameters.
name: overtake_oncoming
description: ego overtakes a slower car before an oncoming car arrives
road:
  type: straight
  lanes: 2
  lane_width: 3.5
  length: 1200.0
time:
  slice_duration: 2.0
  slices: 15
actors:
  ego:
    heading_intervals_deg: [[0, 0], [-10, 10]]
    initial: {heading_deg: 0}
  other:
    heading_intervals_deg: [[0, 0]]
    initial: {heading_deg: 0}
  oncoming:
    heading_intervals_deg: [[180, 180]]
    initial: {heading_deg: 180}
quantities:
  # Free road between ego's front and the slow car's rear [m]
  gap: other.rear - ego.front
constraints:
  - ego.x@0 == 20
always:
  - speed(other, 8, 16)
  - speed(ego, 5, 30)
  - speed(oncoming, 10, 25)
  - in_lane(oncoming, left)
scenes:
  - name: follow
    all:
      - in_lane(ego, right)
      - in_lane(other, right)
      - headway(ego, other, 1.0)
      - ahead_of(oncoming, ego, 50)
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
