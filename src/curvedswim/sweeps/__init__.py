"""Sweeps: one-parameter sweeps, grids of parameters, their chunk store and the dask cluster."""
