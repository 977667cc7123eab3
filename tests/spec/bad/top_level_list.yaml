# expect: a scenario must be a mapping with keys road, time, actors, scenes
# line: 3
- road: {type: straight}  # <-
- time: 2
