"""The paper's figures (Sassali & Pieters), from its four protocols (app/evaluation/README.md)."""

P1_MEAN_CM = {"right": (3.0, 3.3), "left": (6.4, 6.7)}  # camera frame, over the two definitions
P1_STD_CM = 0.5
P1_WORKPLANE_MINUS_CAMERA_CM = -0.5
P1_ARUCO_VS_CLICKED_CM = 0.4  # at most this far apart
P2: dict[
    str, dict[str, float | None]
] = {  # success over l in {10, 8, 6, 4, 2} cm (N = 50); None: not reported (overshoot helps)
    "right": {"B1": 0.60, "B2": 0.80, "B3": None, "B4": None},
    "left": {"B1": None, "B2": None, "B3": 0.36, "B4": 0.18},
}
P2_LARGE_SPACING = 1.0  # l >= 20 cm: every bolt
P3: dict[str, dict[str, float]] = {  # success per area side (cm)
    "right": {"20": 1.0, "10": 0.7292, "5": 0.2094},
    "left": {"20": 1.0, "10": 0.5667, "5": 0.0797},
}
P4: dict[str, dict[str, tuple[float, float]]] = {  # success ranges
    "right": {"pick": (0.813, 0.844), "place_and_give": (0.750, 0.969)},
    "left": {"pick": (0.438, 0.688), "place_and_give": (0.813, 0.861)},
}
