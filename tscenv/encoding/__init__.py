"""Linear encoding for z3: Construction 2 dynamics, atoms, scenes and the BMC unrolling."""
