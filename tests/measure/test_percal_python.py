"""Tests of the `percal` Python module, run by /usr/bin/python3 from CTest (measure_python).

argv: PERCAL_SOURCE_DIR PERCAL_SHARED_DIR WORK_DIR
"""
import math
import os
import sys
import unittest

import numpy as np

import percal

SOURCE_DIR, SHARED_DIR, WORK_DIR = sys.argv[1:4]
PLANES = os.path.join(SHARED_DIR, "reference", "perceptual_planes")
os.makedirs(WORK_DIR, exist_ok=True)


def reference_measure():
    if not os.path.isdir(PLANES):
        print(f"SKIP: {PLANES} is absent")
        raise unittest.SkipTest(f"{PLANES} is absent")
    return percal.Measure.import_reference(PLANES)


class MeasureTest(unittest.TestCase):
    def test_readme_example_on_arrays(self):
        m = reference_measure()
        out = m.evaluate("roll", 15.0, np.array([0, 5, 10, 15, 20, 25.0]))
        np.testing.assert_allclose(out[:5], [50.0, 62.34, 74.68, 87.15, 99.19], atol=0.005)
        self.assertTrue(math.isnan(out[5]))
        self.assertIn("outside", m.undefined_reason("roll", 15.0, 25.0))

    def test_agrees_with_scipy_griddata(self):
        m = reference_measure()
        from scipy import interpolate  # python3-scipy (scripts/setup.sh)
        import json
        rng = np.random.default_rng(5)
        files = {"pitch": "pitch_plane.json", "roll": "roll_plane.json", "hfov": "fov_plane.json", "xi": "distortion_plane.json"}
        for parameter, name in files.items():
            with open(os.path.join(PLANES, name)) as f:
                plane = json.load(f)
            v, e = np.array(plane["value"]), np.array(plane["error"])
            if parameter in ("roll", "hfov"):
                v, e = np.array([x * 180 / np.pi for x in plane["value"]]), np.array([x * 180 / np.pi for x in plane["error"]])
            qv = rng.uniform(v.min(), v.max(), (50, 40))
            qe = rng.uniform(e.min(), e.max(), (50, 40))
            theirs = interpolate.griddata((e, v), np.array(plane["perception"]) * 50 + 50, (qe, qv))
            ours = m.evaluate(parameter, qv, qe)
            self.assertEqual(ours.shape, (50, 40))
            self.assertLess(np.max(np.abs(ours - theirs)), 1e-9, parameter)

    def test_save_load_grid_and_score(self):
        m = reference_measure()
        path = os.path.join(WORK_DIR, "py_measure.json")
        m.save(path)
        back = percal.Measure.load(path)
        self.assertEqual(sorted(back.parameters), ["hfov", "pitch", "roll", "xi"])
        g = back.grid("hfov")
        self.assertEqual(g["percent"].shape, (15, 15))
        self.assertAlmostEqual(g["value_nodes"][0], 20.0)
        gt, est = np.array([10.0, 10.0]), np.array([10.0, 15.0])
        np.testing.assert_allclose(back.score("roll", gt, est), back.evaluate("roll", gt, est - gt))
        self.assertEqual(back.score("roll", gt, est)[0], 50.0)

    def test_bad_input(self):
        with self.assertRaises(RuntimeError):
            percal.Measure.load(os.path.join(WORK_DIR, "missing.json"))
        m = reference_measure()
        with self.assertRaises(ValueError):
            m.evaluate("yaw", 0.0, 0.0)
        self.assertTrue(np.isnan(m.evaluate("xi", np.nan, 0.1)))

    def test_combine(self):
        np.testing.assert_allclose(percent := percal.combine([np.array([70.0, 50.0]), np.array([75.0, 60.0])]), [85.0, 60.0])
        self.assertEqual(percent.shape, (2,))
        self.assertEqual(percal.combine([70.0, 75.0], rule="maximum"), 75.0)

    def test_score_predictions_example(self):
        m = reference_measure()
        csv = os.path.join(SOURCE_DIR, "measure", "examples", "geocalib_predictions.csv")
        gt = ["gt_roll_deg=roll:deg", "gt_pitch_deg=pitch:deg", "gt_vfov_deg=vfov:deg", "gt_xi=xi"]
        result = percal.score_predictions(m, csv, gt=gt, preset="geocalib", resamples=200)
        # The preset is GeoCalib's signs and focal FoV, written out by hand.
        by_hand = percal.score_predictions(
            m, csv, gt=gt, est=["roll=roll:rad:right-down", "pitch=pitch:rad:up", "vfov=vfov_focal:rad"], resamples=200)
        self.assertEqual([s["mean"] for s in result["summary"]], [s["mean"] for s in by_hand["summary"]])
        images = result["images"]
        self.assertEqual(len(images), 32)
        self.assertEqual({i["method"] for i in images}, {"geocalib", "baseline_net"})
        nan_row = [i for i in images if i["method"] == "baseline_net" and i["image_id"] == "img005"][0]
        self.assertEqual(nan_row["hfov"]["reason_code"], "nan")
        self.assertTrue(math.isnan(nan_row["hfov"]["measure"]))
        for s in result["summary"]:
            self.assertGreaterEqual(s["mean"], 50.0)
        self.assertEqual(len(result["comparison"]), 4)

    def test_main_job_builds_the_module(self):
        # The Quick start runs only scripts/main_job.sh: it must build the module too.
        with open(os.path.join(SOURCE_DIR, "scripts", "main_job.sh")) as f:
            build_lines = [line for line in f if "scripts/build.sh" in line and not line.lstrip().startswith("#")]
        self.assertEqual(len(build_lines), 1, build_lines)
        self.assertIn("percal_python", build_lines[0].split())

    def test_horizon_midpoint(self):
        self.assertAlmostEqual(percal.horizon_midpoint(640, 480, 500.0, 0.0, 0.0), 0.0)
        self.assertGreater(percal.horizon_midpoint(640, 480, 500.0, 0.0, 0.1), 0.0)  # looks down: horizon up
        with self.assertRaises(ValueError):
            percal.horizon_midpoint(0, 480, 500.0, 0.0, 0.0)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
