"""Simulated MAVLink vehicles that behave like ArduPilot in GUIDED.

Empty until issue 4.
"""
