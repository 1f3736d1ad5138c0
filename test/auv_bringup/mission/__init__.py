"""Tests of auv_bringup: mission."""
