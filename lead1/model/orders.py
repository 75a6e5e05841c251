"""The learner's tree search orders, by name: a module of its own so that the command
line can list them (``--search``) without importing the world model."""
from __future__ import annotations

#: search orders: the paper's, the shallowest tree (with the frame rule), shallowest without it,
#: and shallowest laws shared by cells relative to the agent and the cell
SEARCHES = ("paper", "shallowest", "shallowest_plain", "relative")
