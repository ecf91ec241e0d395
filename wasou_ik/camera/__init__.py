"""Cameras (paper STEP 4): calibration, pose from 3D–2D pairs, time sync, projection, labels.

OpenCV does all camera maths. Lengths are millimetres (world and ``tvec``), pixels follow
OpenCV's convention. Modules, one idea each:

* :mod:`.camera_file` — :class:`Camera` and its JSON file (``load_camera`` / ``save_camera``);
* :mod:`.chessboard` — board corners with sub-pixel refinement, board model points;
* :mod:`.calibration` — ``calibrate_camera`` (intrinsics + distortion, RMS per image);
* :mod:`.video_frames` — sharp, well-spread calibration frames from a video;
* :mod:`.extrinsics` — ``solve_extrinsics`` (RANSAC PnP + LM, per-point errors, outliers);
* :mod:`.points_file` — clicked points ``frame, joint, x, y``;
* :mod:`.timesync` — exact mocap ↔ video frame mapping;
* :mod:`.projection` — ``project_points`` with visibility;
* :mod:`.coco` — COCO keypoint export and per-frame CSV;
* :mod:`.labels_3d` — camera-frame 3D labels with the camera (``labels_3d.json`` / ``.npz``);
* :mod:`.joint_sets` — COCO-17, Human3.6M-17 and the rig's 25 from the rig (``data/joint_sets``);
* :mod:`.keypoint_meta` — OKS sigmas, flip pairs, links, MMPose / Detectron2 metadata;
* :mod:`.self_occlusion` — capsule proxy of the actor and the depth test behind the body;
* :mod:`.dataset` — every label file of one camera (the per-camera layout);
* :mod:`.overlay` — Fig. 9 style overlays;
* :mod:`.synthetic` — ``synthetic_camera`` looking at a point;
* :mod:`.export` — reconstruction → COCO JSON, CSV and overlays (what ``wasou-ik project`` runs).
"""

from .calibration import CalibrationResult, calibrate_camera
from .camera_file import Camera, load_camera, save_camera
from .extrinsics import ExtrinsicsResult, solve_extrinsics
from .projection import Projection, project_points
from .synthetic import synthetic_camera
from .timesync import TimeSync

__all__ = [
    "Camera", "load_camera", "save_camera", "CalibrationResult", "calibrate_camera",
    "ExtrinsicsResult", "solve_extrinsics", "Projection", "project_points", "synthetic_camera", "TimeSync",
]
