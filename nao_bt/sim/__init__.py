"""Simulation: the only package that talks to PyBullet (world, Nao, walk engine, person, sonars, cameras)."""
