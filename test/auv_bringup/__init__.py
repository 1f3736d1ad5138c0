"""Tests of auv_bringup by concern: bags, analysis, campaign, scenario, engine, mission."""
