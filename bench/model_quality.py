#!/usr/bin/python3
"""The quality figures of a model folder, as models/umf-small/README.md and docs/BENCHMARKS.md
report them, from the `umf` binary alone.

  bench/model_quality.py [--model DIR] [--corpus out/corpus] [--clips 40] [--seeds 1,2,3]
                         [--input-limit S] [--stage-ratio R] [--cfg W] [--response-cfg W]
                         [--response-steps S] [--response-candidates K] [--no-foot-lock]

1. VAE: `umf vae roundtrip` of every clip of the corpus' test split; the mean joint position
   error pooled over person-frames (each clip's error weighted by persons x frames).
2. Round trip: `umf score` (kinematic) of the first --clips round-tripped test clips, and of the
   same clips as they are; means over persons of penetration, floating, foot skating, jitter.
3. Generation: the ten prompts of the model README, `umf generate --seed S` for every seed,
   each scored with `umf score`: a row per prompt (first seed) with the pelvis' path length and
   height range, and means over every person of every seed, with the count of plausible scenes;
   for the prompts of several people, each seed's closest approach of two people (pelvis to
   pelvis) and of a hand to another person's torso (pelvis, spines, neck), the contact an
   embrace or a handshake needs.

The last line of stdout is the figures as one JSON object. Needs python3 and numpy (installed
by scripts/setup). Work files go to a temporary folder, removed at the end.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

PROMPTS = [
    ("a person walks forward.", 1),
    ("a person runs forward quickly.", 1),
    ("someone jumps up and down.", 1),
    ("a person waves with the right hand.", 1),
    ("a person squats down and stands up.", 1),
    ("two people walk up to each other and embrace.", 2),
    ("two people bow to each other politely.", 2),
    ("two people run, one chasing the other.", 2),
    ("three people walk side by side.", 3),
    ("a group of four holds hands and dances in a ring.", 4),
]
SCORES = ["penetration_mm", "float_mm", "skate_mm", "jitter"]
PELVIS = 0
HANDS = [20, 21]
TORSO = [0, 3, 6, 9, 12]  # pelvis, the three spine joints, neck


def fail(what, problem):
    print(f"model_quality: {what}: {problem}", file=sys.stderr)
    sys.exit(1)


def run(cmd):
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        last = (out.stderr.strip().splitlines() or ["(no message)"])[-1]
        fail(" ".join(cmd[:3]), last)
    return out.stdout


def score(umf, scene, report):
    run([umf, "score", scene, "--json", report])
    with open(report) as f:
        return json.load(f)


def mean_scores(reports):
    persons = [p for r in reports for p in r["persons"]]
    return {k: float(np.mean([p[k] for p in persons])) for k in SCORES}


def reconstruction_error(umf, model, corpus, ids, work, input_limit):
    total = weight = 0.0
    pattern = re.compile(r"reconstruction error ([0-9.]+) mm .*?(\d+) person\(s\), (\d+) frames")
    for clip in ids:
        cmd = [umf, "vae", "roundtrip", f"{corpus}/motions/{clip}.npz", "--out",
               f"{work}/{clip}.npz"] + (["--model", model] if model else [])
        if input_limit is not None:
            cmd += ["--input-limit", str(input_limit)]
        m = pattern.search(run(cmd))
        if not m:
            fail(clip, "umf vae roundtrip printed no reconstruction error")
        w = int(m.group(2)) * int(m.group(3))
        total += float(m.group(1)) * w
        weight += w
    return total / weight, int(weight)


def pelvis_figures(scene):
    p_W = np.load(scene)["joints"][:, :, PELVIS, :]  # (N, T, 3), metres, Z-up
    path_m = float(np.linalg.norm(np.diff(p_W[:, :, :2], axis=1), axis=2).sum(axis=1).mean())
    return path_m, float(p_W[:, :, 2].min()), float(p_W[:, :, 2].max())


def closest_approach(scene):
    """(pelvis to pelvis, hand to another's torso): the least distances in metres over every
    pair of people and every frame; None for one person."""
    p_W = np.load(scene)["joints"]  # (N, T, 22, 3)
    if p_W.shape[0] < 2:
        return None
    pelvis = hand = np.inf
    for a in range(p_W.shape[0]):
        for b in range(p_W.shape[0]):
            if a == b:
                continue
            if a < b:
                d = np.linalg.norm(p_W[a, :, PELVIS, :2] - p_W[b, :, PELVIS, :2], axis=1)
                pelvis = min(pelvis, float(d.min()))
            hands, torso = p_W[a][:, HANDS, None, :], p_W[b][:, None, TORSO, :]
            hand = min(hand, float(np.linalg.norm(hands - torso, axis=3).min()))
    return pelvis, hand


def generation_figures(a, seeds, work, figures):
    print("generation (umf generate; the row: seed %d):" % seeds[0])
    print("| prompt | N | pelvis path (m) | pelvis height (m) | penetration mm | float mm | skate mm | "
          "verdict | closest pelvis (m), each seed | closest hand-torso (m), each seed |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    reports, plausible, approaches = [], 0, {}
    for i, (prompt, people) in enumerate(PROMPTS):
        row, closest = "", []
        for seed in seeds:
            scene = f"{work}/p{i}_s{seed}.npz"
            run([a.umf, "generate", "--text", prompt, "--people", str(people), "--seed",
                 str(seed), "--out", scene] + (["--model", a.model] if a.model else []) +
                (["--stage-ratio", str(a.stage_ratio)] if a.stage_ratio is not None else []) +
                (["--cfg", str(a.cfg)] if a.cfg is not None else []) +
                (["--response-cfg", str(a.response_cfg)] if a.response_cfg is not None else []) +
                (["--response-steps", str(a.response_steps)] if a.response_steps is not None else []) +
                (["--response-candidates", str(a.response_candidates)]
                 if a.response_candidates is not None else []) +
                (["--no-foot-lock"] if a.no_foot_lock else []))
            r = score(a.umf, scene, f"{work}/p{i}_s{seed}.json")
            reports.append(r)
            plausible += r["verdict"] == "plausible"
            if people > 1:
                closest.append(closest_approach(scene))
            if seed == seeds[0]:
                path_m, low, high = pelvis_figures(scene)
                s = mean_scores([r])
                row = (f"| {prompt} | {people} | {path_m:.2f} | {low:.2f}..{high:.2f} | "
                       f"{s['penetration_mm']:.1f} | {s['float_mm']:.1f} | "
                       f"{s['skate_mm']:.1f} | {r['verdict']} |")
        if closest:
            approaches[prompt] = [{"pelvis_m": c[0], "hand_torso_m": c[1]} for c in closest]
            row += (" " + " / ".join(f"{c[0]:.2f}" for c in closest) + " | " +
                    " / ".join(f"{c[1]:.2f}" for c in closest) + " |")
        else:
            row += " - | - |"
        print(row)
    gen = mean_scores(reports)
    print(f"over {len(reports)} scenes (seeds {a.seeds}), means over persons: " +
          ", ".join(f"{k} {gen[k]:.2f}" for k in SCORES) +
          f"; {plausible} of {len(reports)} plausible")
    figures["generated"] = gen
    figures["plausible"] = plausible
    figures["scenes"] = len(reports)
    figures["closest_approach"] = approaches


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--umf", default="build/umf", help="the umf binary (default build/umf)")
    ap.add_argument("--model", default=None,
                    help="model folder with vae.safetensors (and flows.safetensors for 3.; "
                         "default the bundled one)")
    ap.add_argument("--corpus", default="out/corpus", help="corpus with a test split")
    ap.add_argument("--clips", type=int, default=40, help="test clips to score (default 40)")
    ap.add_argument("--seeds", default="1,2,3", help="generation seeds (default 1,2,3)")
    ap.add_argument("--input-limit", type=float, default=None,
                    help="umf vae roundtrip's --input-limit (default its own)")
    ap.add_argument("--stage-ratio", type=float, default=None,
                    help="umf generate's --stage-ratio (default its own)")
    ap.add_argument("--cfg", type=float, default=None,
                    help="umf generate's --cfg (default its own)")
    ap.add_argument("--response-cfg", type=float, default=None,
                    help="umf generate's --response-cfg (default its own)")
    ap.add_argument("--response-steps", type=int, default=None,
                    help="umf generate's --response-steps (default its own)")
    ap.add_argument("--response-candidates", type=int, default=None,
                    help="umf generate's --response-candidates (default its own)")
    ap.add_argument("--no-foot-lock", action="store_true",
                    help="umf generate --no-foot-lock (the decoded feet, grounded)")
    ap.add_argument("--no-vae", action="store_true", help="skip 1. and 2. (a flows-only check)")
    ap.add_argument("--no-prompts", action="store_true", help="skip 3. (a folder with a VAE only)")
    a = ap.parse_args()
    try:
        seeds = [int(s) for s in a.seeds.split(",")]
    except ValueError:
        fail("--seeds", f"'{a.seeds}' is not a comma-separated list of integers")
    if a.clips < 1:
        fail("--clips", f"{a.clips}: at least one test clip is needed")
    split = os.path.join(a.corpus, "test.txt")
    if not os.path.isfile(split):
        fail(split, "no test split (build a corpus with `umf corpus build`)")
    with open(split) as f:
        ids = f.read().split()
    if not ids:
        fail(split, "the test split is empty")
    figures = {"model": a.model or "bundled", "corpus": a.corpus}
    with tempfile.TemporaryDirectory(prefix="umf-quality-") as work:
        if not a.no_vae:
            err, samples = reconstruction_error(a.umf, a.model, a.corpus, ids, work,
                                                a.input_limit)
            print(f"VAE: corpus test split ({len(ids)} clips, {samples} person-frames): {err:.1f} mm")
            figures["test_split_mm"] = err
            first = ids[: a.clips]
            rt = mean_scores([score(a.umf, f"{work}/{c}.npz", f"{work}/{c}.rt.json") for c in first])
            own = mean_scores([score(a.umf, f"{a.corpus}/motions/{c}.npz", f"{work}/{c}.json")
                               for c in first])
            print(f"round trip of the first {len(first)} test clips (umf score, means over persons):")
            for k in SCORES:
                print(f"  {k:16s} {rt[k]:9.2f}   (the clips as they are: {own[k]:.2f})")
            figures["roundtrip"] = rt
            figures["corpus_clips"] = own
        if not a.no_prompts:
            generation_figures(a, seeds, work, figures)
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
