"""Periodic orbits: the period map, steady states found directly, and their continuation along
a parameter."""
