# expect: a scenario must be a mapping
# line: 3
just some text  # <-
