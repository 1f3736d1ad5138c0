"""Tests of auv_bringup: engine."""
