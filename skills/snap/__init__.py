"""Snap-to-target: from gesture points, detections and speech to one object or place area.

Each :class:`~skills.snap.server.SnapServer` runs one :class:`~skills.snap.strategy.SnapStrategy`
for one goal; several servers read the same :class:`~skills.snap.inputs.SnapInputs` at once.
"""
