"""The paper's evaluation protocols P1-P4 on the simulated cell, and their reports."""
