#!/usr/bin/python3
"""Compares two stimulus sets: compare_stimulus_sets.py REFERENCE OTHER (exit 1 if they differ).

Byte-identical is expected, nearly always, when both sides render with the same threads
per Blender worker (the test renders its reference with 1 thread per worker, like each 1-CPU
task), but Cycles is not strictly deterministic run to run. The same job, alone in a fresh
Blender process with 1 thread, gave 0.3-1.4 % of pixels off by up to 1e-4 (relative, linear)
in every one of several runs, with Embree or BVH2, with the world's importance sampling on or
off, with `blender -t 1` and with address randomisation off (setarch -R); an adaptive-sampling
decision can flip with it. After tone mapping most images still come out byte-identical; a
few differ by 1/255 on some pixels, and with several threads by up to 4/255 on well under 1 %.
So: same pairs in the same order; manifest lines equal with floats within 1e-6, except
mean_brightness (computed from the pixels), which may differ by what the image tolerance
allows (6/255 on 2 % of the pixels: 4.7e-4), and the display transform and quality figures
(also from the pixels) within FIGURE_TOLERANCE; every image byte-identical or within 6/255 per
pixel with at most 2 % of pixels differing by more than 1e-6 (OpenImageIO's idiff). The
count of byte-identical images is printed.
"""
import filecmp, json, math, os, subprocess, sys
ref, got = sys.argv[1], sys.argv[2]
load = lambda d: [json.loads(l) for l in open(os.path.join(d, "manifest.jsonl")) if l.strip()]
PIXEL_DERIVED_TOLERANCE = {"mean_brightness": 6 / 255 * 0.02}
def close(a, b, abs_tol=1e-9):
    if isinstance(a, float) or isinstance(b, float):
        return isinstance(a, (int, float)) and isinstance(b, (int, float)) and math.isclose(a, b, rel_tol=1e-6, abs_tol=abs_tol)
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(field_close(k, a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(close(x, y) for x, y in zip(a, b))
    return a == b
# The display transform and the quality figures (issue 13) are computed from the renders'
# pixels too: within what the image tolerance can move a percentile, a share or a residual.
FIGURE_TOLERANCE = {"object_clipped": 0.03, "background_clipped": 0.03, "shading_range": 0.03, "speckle": 0.03, "noise_rms": 1.0}
def figures_close(a, b):
    if not isinstance(a, dict) or not isinstance(b, dict) or a.keys() != b.keys():
        return False
    for k in a:
        if k in ("object_pixels", "noise_pixels"):
            if abs(a[k] - b[k]) > 0.02 * max(a[k], b[k]) + 2:
                return False
        elif abs(a[k] - b[k]) > FIGURE_TOLERANCE.get(k, 1e-9):
            return False
    return True
def field_close(key, a, b):
    if key == "quality":
        return isinstance(a, dict) and isinstance(b, dict) and a.keys() == b.keys() and all(figures_close(a[k], b[k]) for k in a)
    if key == "display_transform":
        return (isinstance(a, dict) and isinstance(b, dict) and a.get("curve") == b.get("curve") and a.get("rule") == b.get("rule")
                and math.isclose(a["exposure"], b["exposure"], rel_tol=0.02) and abs(a["exposure_ev"] - b["exposure_ev"]) < 0.03)
    return close(a, b, PIXEL_DERIVED_TOLERANCE.get(key, 1e-9))
r, g = load(ref), load(got)
assert [x["id"] for x in g] == [x["id"] for x in r], "pairs or their order differ"
identical_lines = sum(a == b for a, b in zip(r, g))
identical = tolerated = 0
for a, b in zip(r, g):
    if not close(a, b):
        keys = [k for k in a if k not in b or not field_close(k, a[k], b[k])]
        raise AssertionError(f"manifest line of {a['id']} differs beyond tolerance in {keys}: "
                             + "; ".join(f"{k}: {a.get(k)} vs {b.get(k)}" for k in keys))
    for rel in a["images"].values():
        x, y = os.path.join(ref, rel), os.path.join(got, rel)
        if filecmp.cmp(x, y, shallow=False):
            identical += 1
            continue
        out = subprocess.run(["idiff", "-v", "-fail", "0.000001", "-failpercent", "2", "-hardfail", "0.0236", "-warn", "0.0236", x, y],
                             capture_output=True, text=True)
        assert out.returncode == 0, f"{rel} differs beyond tolerance:\n{out.stdout}"
        tolerated += 1
        detail = "; ".join(l.strip() for l in out.stdout.splitlines() if "Max error" in l or "over 1e-06" in l)
        print(f"  {rel}: not byte-identical, within tolerance ({detail})")
print(f"merged set == reference: {len(g)} pairs ({identical_lines} manifest lines identical), "
      f"{identical} images byte-identical, {tolerated} within tolerance")
