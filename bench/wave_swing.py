#!/usr/bin/python3
"""The wave's swing of each scene file's first person: how far its raised hand swings from side
to side, how often, and how fast the wrist moves while raised.

  bench/wave_swing.py SCENE.npz [SCENE.npz ...]

A hand is raised on the frames its wrist (SMPL joint 20 left, 21 right) is above the head (joint
15); of the two, the one raised longer is measured. Across: the wrist's position against the
head along the hips' axis (left hip minus right hip, in the ground plane), its peak-to-peak over
the raised frames, metres. Swings per second: the sign changes of that coordinate's per-frame
change (after a 3-frame running mean, so a frame's noise is no swing), halved, over the seconds
raised. Speed: the wrist's mean speed over the raised frames, m/s (it includes the arm's rise
and fall). docs/BENCHMARKS.md "The swings" measured the bundled model's waves
(`umf generate --text "a person waves with the right hand." --seed S`) and the corpus' with it.
The last line of stdout is the figures as one JSON object. Needs python3 and numpy.
"""
import json
import os
import sys

import numpy as np

LEFT_WRIST, RIGHT_WRIST, HEAD, LEFT_HIP, RIGHT_HIP = 20, 21, 15, 1, 2
MIN_RAISED_FRAMES = 10


def swing(joints, fps, wrist):
    """The swing of one wrist, or None when it is raised on fewer than MIN_RAISED_FRAMES."""
    raised = joints[:, wrist, 2] > joints[:, HEAD, 2]
    if raised.sum() < MIN_RAISED_FRAMES:
        return None
    hips = joints[:, LEFT_HIP, :2] - joints[:, RIGHT_HIP, :2]
    hips /= np.maximum(np.linalg.norm(hips, axis=1, keepdims=True), 1e-9)
    across = ((joints[:, wrist, :2] - joints[:, HEAD, :2]) * hips).sum(axis=1)[raised]
    change = np.convolve(np.diff(across), np.ones(3) / 3, "same")
    seconds = raised.sum() / fps
    speed = np.linalg.norm(np.diff(joints[:, wrist], axis=0), axis=1) * fps
    return {"across_m": float(across.max() - across.min()),
            "swings_per_s": float(((change[1:] * change[:-1]) < 0).sum() / 2 / seconds),
            "raised_s": float(seconds), "speed_mps": float(speed[raised[1:]].mean())}


def measure(path):
    try:
        with np.load(path, allow_pickle=True) as z:
            joints, fps = np.asarray(z["joints"], dtype=np.float64), float(z["fps"])
    except (OSError, KeyError, ValueError) as e:
        sys.exit(f"{path}: not a scene file ({e})")
    if joints.ndim != 4 or joints.shape[2:] != (22, 3) or not fps > 0:
        sys.exit(f"{path}: not a scene of 22-joint people")
    found = {side: swing(joints[0], fps, w) for side, w in (("left", LEFT_WRIST),
                                                            ("right", RIGHT_WRIST))}
    found = {side: s for side, s in found.items() if s is not None}
    if not found:
        return None
    side = max(found, key=lambda k: found[k]["raised_s"])
    return dict(found[side], hand=side)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__.split("\n\n")[1].strip())
    out = {}
    for path in sys.argv[1:]:
        s = measure(path)
        out[path] = s
        name = os.path.basename(path)
        if s is None:
            print(f"{name}: no hand over the head")
        else:
            print(f"{name}: {s['hand']} hand, {s['across_m']:.2f} m across, "
                  f"{s['swings_per_s']:.1f} swings/s over {s['raised_s']:.1f} s raised, "
                  f"wrist {s['speed_mps']:.2f} m/s")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
