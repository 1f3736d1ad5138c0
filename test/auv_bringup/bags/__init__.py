"""Tests of auv_bringup: bags."""
