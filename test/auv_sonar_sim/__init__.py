"""Tests of the auv_sonar_sim package."""
