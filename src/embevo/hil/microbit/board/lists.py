# ruff: noqa: F821
# The lists of a run on the micro:bit board (an overlay, run after seed.py in the board's
# namespace: see base.py), made once, before the other overlays of INIT and the rest of the
# board's code compile: so they sit low on the heap, out of the way of those compiles, and
# no slot makes a list that outlives it.
champion = challenger = hall = entries = readings = None
gc.collect()
readings = [0.0] * (n_in + 2)  # and the two speeds (step.py)
champion = [0.0] * ((n_in + 1) * int(head.split(b" ")[2]))  # n_out outputs
challenger = [0.0] * len(champion)
reign = [0, 0, 0, hall_of_fame_size or 0]  # and the number of the spare genome file (tell.py)
hall = []
# the hall's entries, made now (with no bound, they are made as they come); an entry's
# genome is in a file of its own, hil_h<n> for its number n (tell.py)
entries = [[0, 0, 0, 0, g] for g in range(hall_of_fame_size or 0)]
