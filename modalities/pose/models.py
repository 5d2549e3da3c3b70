"""The pose estimators' model files (BlazePose, from mediapipe's wheel); the registry itself is
:mod:`modalities.models`."""

from __future__ import annotations

from modalities.models import ModelFile

BLAZEPOSE_DETECTOR = ModelFile(
    "pose_detection.tflite", "mediapipe==0.10.21", "mediapipe/modules/pose_detection/pose_detection.tflite",
    "9ba9dd3d42efaaba86b4ff0122b06f29c4122e756b329d89dca1e297fd8f866c", "Apache-2.0",
)  # fmt: skip
BLAZEPOSE_LANDMARKS = ModelFile(
    "pose_landmark_full.tflite", "mediapipe==0.10.21", "mediapipe/modules/pose_landmark/pose_landmark_full.tflite",
    "e9a5c5cb17f736fafd4c2ec1da3b3d331d6edbe8a0d32395855aeb2cdfd64b9f", "Apache-2.0",
)  # fmt: skip
MODEL_FILES = (BLAZEPOSE_DETECTOR, BLAZEPOSE_LANDMARKS)
