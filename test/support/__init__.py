"""Helpers shared by the tests (no tests here): paths, the ROS environment, processes with
deadlines, waiting and spinning, in-process node harnesses, the conformance checker."""
