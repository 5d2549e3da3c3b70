"""Opening ONNX models with onnxruntime, with errors that name the file."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from modalities.models import ModelError


def open_session(path: str | Path, threads: int = 2) -> Any:
    """An onnxruntime ``InferenceSession`` on the CPU.

    Raises:
        ModelError: the file is missing or is not a model onnxruntime can load.
    """
    import onnxruntime as ort

    path = Path(path)
    if not path.is_file():
        raise ModelError(f"ONNX model {path}: no such file")
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.log_severity_level = 3
    try:
        return ort.InferenceSession(str(path), sess_options=options, providers=["CPUExecutionProvider"])
    except Exception as e:  # onnxruntime raises its own untyped errors
        raise ModelError(f"ONNX model {path}: onnxruntime cannot load it ({e})") from e


def static_input_size(session: Any) -> tuple[int, int] | None:
    """(width, height) of an NCHW image input with fixed sizes, else None."""
    shape = session.get_inputs()[0].shape
    if len(shape) == 4 and isinstance(shape[2], int) and isinstance(shape[3], int):
        return int(shape[3]), int(shape[2])
    return None
