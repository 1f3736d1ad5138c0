"""Tests of auv_bringup: campaign."""
