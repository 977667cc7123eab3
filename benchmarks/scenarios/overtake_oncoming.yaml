# Overtaking on a two-lane rural road against oncoming traffic: ego follows a slow car (other) in the
# right lane, ahead of which another (front) drives; ego pulls out into the oncoming lane, passes
# other and cuts back into the gap between the two before the oncoming car arrives, which then
# passes them all in its lane. A scenario where a random sampler rarely succeeds
# (benchmarks.peers' hard case): the pass has to fit into the window the oncoming car leaves, and
# the cut-in into the gap the two slow cars leave.
description: ego overtakes a slow car and cuts into the gap ahead of it before an oncoming car
road:
  type: straight
  lanes: 2
  lane_width: 3.0
  length: 1500.0
time:
  slice_duration: 2.0
  slices: 14
actors:
  ego:
    heading_intervals_deg: [[0, 0], [-10, 10]]
    initial: {heading_deg: 0}
  other:
    heading_intervals_deg: [[0, 0]]
  front:
    heading_intervals_deg: [[0, 0]]
  oncoming:
    heading_intervals_deg: [[180, 180]]
    initial: {heading_deg: 180}
constraints:
  - ego.x@0 == 20
always:
  - speed(ego, 5, 33)
  - speed(other, 8, 20)
  - speed(oncoming, 10, 25)
  - in_lane(oncoming, left)
  - in_lane(other, right)
  - speed(front, 8, 20)
  - in_lane(front, right)
  - ahead_of(front, other, 0)
scenes:
  - name: follow
    all:
      - in_lane(ego, right)
      - headway(ego, other, 1.0)
      - oncoming.x - other.x >= 60
  - name: pull_out
    all:
      - ahead_of(other, ego, 0)
      - oncoming.x - ego.x >= 40
  - name: pass
    all:
      - in_lane(ego, left)
      - oncoming.x - ego.x >= 20
  - name: cut_in
    all:
      - ahead_of(ego, other, 0)
      - ahead_of(front, ego, 0)
  - name: lead
    all:
      - in_lane(ego, right)
      - ahead_of(ego, other, 5)
      - ahead_of(front, ego, 5)
  - name: met
    all:
      - in_lane(ego, right)
      - ahead_of(ego, other, 5)
      - ahead_of(front, ego, 5)
      - other.x - oncoming.x >= 10
