"""Simulated parts of the cell: a camera that renders the board and the operator into colour,
depth and 2-D keypoints, and an operator who points. Shared by the tests and the demo."""
