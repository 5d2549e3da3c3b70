"""The outer ring: the command line, the cell's assembly, the simulator, ROS, the viewer."""

PACKAGES = ("app", "modalities", "skills", "trees")  # the project's own top-level packages
