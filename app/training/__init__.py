"""Training the cell's own models (`python -m app train-...`): recipes in code, seeded, their weights pinned by hash."""
