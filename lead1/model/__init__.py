"""The world model's Python faces: the janus bridge, the vocabulary, the learned model,
the goal test, the planner, the readable laws and transitions files. The logic itself is
Prolog's (``prolog/``)."""
