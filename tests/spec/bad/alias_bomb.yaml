# expect: expands to more than 100000 values
# 'billion laughs': nested aliases that expand to 10^7 values
road: {type: straight, lanes: 2, length: 500.0}
time: {slice_duration: 2.0, slices: 4}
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
x0: &x0 [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
x1: &x1 [*x0, *x0, *x0, *x0, *x0, *x0, *x0, *x0, *x0, *x0]
x2: &x2 [*x1, *x1, *x1, *x1, *x1, *x1, *x1, *x1, *x1, *x1]
x3: &x3 [*x2, *x2, *x2, *x2, *x2, *x2, *x2, *x2, *x2, *x2]
x4: &x4 [*x3, *x3, *x3, *x3, *x3, *x3, *x3, *x3, *x3, *x3]
x5: &x5 [*x4, *x4, *x4, *x4, *x4, *x4, *x4, *x4, *x4, *x4]
x6: &x6 [*x5, *x5, *x5, *x5, *x5, *x5, *x5, *x5, *x5, *x5]
