"""Tests of the auv_dynamics package."""
