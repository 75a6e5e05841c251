"""Agents: LEAD1 and the two baselines, all behind one interface (:mod:`lead1.agents.base`)."""
