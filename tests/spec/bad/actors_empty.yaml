# expect: needs at least one actor
# line: 5
road: {type: straight, lanes: 2, length: 500.0}
time: {slice_duration: 2.0, slices: 4}
actors: {}  # <-
scenes:
  - name: drive
    all:
      - stopped(ego)
