"""Analysis of a run: the mission record, metrics, figures and the ``auv-analyze`` command."""
