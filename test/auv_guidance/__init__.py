"""Tests of the auv_guidance package."""
