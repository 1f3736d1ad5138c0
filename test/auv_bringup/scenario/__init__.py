"""Tests of auv_bringup: scenario."""
