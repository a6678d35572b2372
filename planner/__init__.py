"""Truck-drone delivery planner."""
