"""Tests of auv_bringup: analysis."""
