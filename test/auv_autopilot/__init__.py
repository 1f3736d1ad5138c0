"""Tests of the auv_autopilot package."""
