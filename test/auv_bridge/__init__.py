"""Tests of the auv_bridge package."""
