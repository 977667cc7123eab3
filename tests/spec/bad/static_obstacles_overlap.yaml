# expect: static obstacles 'wreck1' and 'wreck2' overlap by
# Two wrecks 2 m apart, the second turned by 20 deg: their bodies overlap, and the encoding never
# relates two static obstacles, so only the spec check can refuse it.
road: {type: straight, lanes: 2, lane_width: 4.0, length: 200.0}
time: {slice_duration: 1.0, slices: 4}
actors:
  ego:
    heading_intervals_deg: [[0, 0]]
  wreck1:
    static: {x: 100.0, y: -2.0, heading_deg: 0}
  wreck2:
    static: {x: 102.0, y: -2.0, heading_deg: 20}
scenes:
  - name: go
    all: ['speed(ego, 5, 30)']
