#!/usr/bin/python3
"""A corpus folder whose training split holds each one-person clip with an in-place action
(anything but locomotion: a wave, a bow, a jump, a squat, ...) 1 + --extra times, the rest once;
with --groups, every clip with an in-place action, whatever its number of people (a pair's bow,
a hug, a ring dance, ...).

  runs/umf-small-pose/oversample.py --corpus out/corpus --out BALANCED [--extra 4] [--groups]
      [--focus wave,jump --focus-extra 14] [--only]

With --focus, a clip with one of the named actions (a jump_forward counts as a jump) gets
--focus-extra copies instead: the VAE's seventh round (models/umf-small/README.md) ran on
waves and jumps fifteen times over, the two actions whose fast limbs it damped. With --only,
the training split holds the clips with a --focus action alone, once each: the VAE's eighth
round (models/umf-small/README.md) learned the waves' and claps' swings on them.

The bundled VAE's fine-tuning ran on it (models/umf-small/README.md): in the corpus such clips
are 80 of the 403 training clips, a wave 10, and a VAE trained on the corpus as it is learns the
common poses and drops the rare ones. The copies are symbolic links (ID + "rN"); the val and test
splits are the corpus' own. Needs python3 and numpy.
"""
import argparse
import json
import os
import sys

import numpy as np

# the corpus' locomotion generators and the standing ones (generator/src/corpus/clips.cpp)
LOCOMOTION = {"walk", "walk_curved", "walk_backward", "walk_sideways", "run", "run_curved", "jog",
              "jog_curved", "turn_in_place", "jump_forward", "stand_idle"}


def actions_of(motion_file):
    with np.load(motion_file, allow_pickle=True) as z:
        raw = z["meta.json"]
        meta = json.loads(raw if isinstance(raw, bytes) else raw.tobytes())
        people = z["joints"].shape[0]
    acts = meta.get("actions") or []
    return people, [a["name"] for person in acts for a in (person or [])]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--corpus", required=True, help="a umf corpus folder")
    ap.add_argument("--out", required=True, help="the folder to make (must not exist)")
    ap.add_argument("--extra", type=int, default=4, help="extra copies of each (default 4)")
    ap.add_argument("--groups", action="store_true",
                    help="also the clips of two or more people with an in-place action")
    ap.add_argument("--focus", default="",
                    help="comma-separated actions whose clips get --focus-extra copies")
    ap.add_argument("--focus-extra", type=int, default=14,
                    help="extra copies of a clip with a --focus action (default 14)")
    ap.add_argument("--only", action="store_true",
                    help="the training split: the clips with a --focus action alone, once each")
    a = ap.parse_args()
    focus = {n for n in a.focus.split(",") if n}
    if "jump" in focus:
        focus.add("jump_forward")
    corpus = os.path.abspath(a.corpus)
    if os.path.exists(a.out):
        sys.exit(f"{a.out}: exists already")
    if a.extra < 0:
        sys.exit(f"--extra {a.extra}: must be 0 or more")
    if a.focus_extra < 0:
        sys.exit(f"--focus-extra {a.focus_extra}: must be 0 or more")
    if a.only and not focus:
        sys.exit("--only: needs --focus")
    train = open(os.path.join(corpus, "train.txt")).read().split()
    tmp = a.out + ".tmp"
    os.makedirs(os.path.join(tmp, "motions"))
    os.makedirs(os.path.join(tmp, "texts"))
    for name in sorted(os.listdir(os.path.join(corpus, "motions"))):
        os.symlink(os.path.join(corpus, "motions", name), os.path.join(tmp, "motions", name))
    for name in sorted(os.listdir(os.path.join(corpus, "texts"))):
        os.symlink(os.path.join(corpus, "texts", name), os.path.join(tmp, "texts", name))
    extra = []
    kept = []
    for clip in train:
        people, actions = actions_of(os.path.join(corpus, "motions", clip + ".npz"))
        focused = any(n in focus for n in actions)
        if a.only:
            if focused:
                kept.append(clip)
            continue
        if not focused and ((people != 1 and not a.groups) or
                            not any(n not in LOCOMOTION for n in actions)):
            continue
        for r in range(1, (a.focus_extra if focused else a.extra) + 1):
            copy = f"{clip}r{r}"
            os.symlink(os.path.join(corpus, "motions", clip + ".npz"),
                       os.path.join(tmp, "motions", copy + ".npz"))
            os.symlink(os.path.join(corpus, "texts", clip + ".txt"),
                       os.path.join(tmp, "texts", copy + ".txt"))
            extra.append(copy)
    with open(os.path.join(tmp, "train.txt"), "w") as f:
        f.write("".join(c + "\n" for c in (kept if a.only else train + extra)))
    for split in ("val", "test"):
        with open(os.path.join(corpus, split + ".txt")) as src, \
                open(os.path.join(tmp, split + ".txt"), "w") as dst:
            dst.write(src.read())
    os.rename(tmp, a.out)
    if a.only:
        print(f"{a.out}: the {len(kept)} training clips with one of {','.join(sorted(focus))}")
        return
    print(f"{a.out}: {len(train)} training clips and {len(extra)} copies of clips with an "
          f"in-place action{'' if a.groups else ' (one person)'}"
          f"{' or one of ' + ','.join(sorted(focus)) if focus else ''}")


if __name__ == "__main__":
    main()
