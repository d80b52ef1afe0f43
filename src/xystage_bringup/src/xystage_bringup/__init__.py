"""xystage_bringup: the user-facing tools of the xystage stack (client, bag report, experiment suite, rviz markers)."""
