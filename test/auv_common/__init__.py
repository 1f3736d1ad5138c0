"""Tests of the auv_common package."""
