"""Import a BVH written by wasou-ik into Blender (headless, default import settings) and compare.

    python scripts/blender_bvh_check.py OUT/reconstruction.bvh [--blender blender]

Blender's importer runs with its defaults (scale 1.0, forward -Z, up Y); every joint's head is
read in world coordinates for a few frames and compared with the project's own reading of the
same file (``load_take``: millimetres, Z up), in metres. A file at real size agrees to well below
a millimetre: one BVH unit is one Blender unit (1 m) at scale 1.0. Needs a ``blender`` binary
(``apt-get install blender``); not part of the test suite.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from wasou_ik.io import load_take

# Run inside Blender. Some distribution builds (Debian's 3.4) ship an importer that opens files
# with mode "rU", which Python 3.11 rejects: the "U" is dropped.
_INSIDE = r'''
import builtins, json, sys
_open = builtins.open
builtins.open = lambda f, mode="r", *a, **k: _open(f, mode.replace("U", ""), *a, **k)
import bpy
path, frames, out = sys.argv[sys.argv.index("--") + 1:]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_anim.bvh(filepath=path)
arm = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"][0]
res = {}
for f in json.loads(frames):
    bpy.context.scene.frame_set(f + 1)  # Blender frame 1 is the file's first frame
    res[f] = {b.name: list(arm.matrix_world @ b.head) for b in arm.pose.bones}
open(out, "w").write(json.dumps({"version": bpy.app.version_string, "heads": res}))
'''


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bvh")
    ap.add_argument("--blender", default="blender")
    args = ap.parse_args()
    take = load_take(args.bvh)
    frames = sorted({0, take.n_frames // 2, take.n_frames - 1})
    with tempfile.TemporaryDirectory() as tmp:
        script, out = Path(tmp) / "inside.py", Path(tmp) / "heads.json"
        script.write_text(_INSIDE)
        subprocess.run([args.blender, "-b", "--python", str(script), "--", args.bvh, json.dumps(frames), str(out)],
                       check=True, capture_output=True)
        got = json.loads(out.read_text())
    worst = 0.0
    for f in frames:
        heads = got["heads"][str(f)]
        for j in take.joints:
            if j in heads:
                worst = max(worst, float(np.abs(np.array(heads[j]) - take.positions[f, take.joints.index(j)] / 1000.0).max()))
    hip = take.positions[frames[0], take.joints.index(take.joints[0])] / 1000.0
    print(f"Blender {got['version']}, default BVH import: {len(take.joints)} joints, frames {frames}; "
          f"max |Blender - load_take| = {worst * 1000:.4f} mm; first root height {hip[2]:.3f} m")
    return 0 if worst < 1e-3 else 1


if __name__ == "__main__":
    sys.exit(main())
