# expect: needs at least one moving actor
# line: 5
road: {type: parking}
time: {slice_duration: 2.0, slices: 4}
actors:  # <-
  other:
    static: {region: bay2}
scenes:
  - name: drive
    all:
      - stopped(other)
