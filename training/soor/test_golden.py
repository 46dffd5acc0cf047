"""The Python encoder reproduces the golden files that the Rust tests also check.

Run: python3 training/soor/test_golden.py   (or pytest). Needs no third-party packages.
"""

import json
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import soor_encoding as enc  # noqa: E402

GOLDEN = os.path.join(HERE, "..", "..", "plugins", "soor", "tests", "golden", "encoding.json")


class GoldenTest(unittest.TestCase):
    def test_encoding_matches_golden(self):
        with open(GOLDEN) as f:
            golden = json.load(f)
        config = golden["config"]
        n = golden["num_objects"]
        self.assertGreater(len(golden["cases"]), 5)
        for case in golden["cases"]:
            objects = [(o["class"], tuple(o["min"]), tuple(o["max"])) for o in case["objects"]]
            pairs = enc.encode_scene(objects, config)
            self.assertEqual([list(p) for p in pairs], case["pairs"], case["name"])
            self.assertEqual(enc.ids(pairs, n, "full"), case["ids_full"], case["name"])
            self.assertEqual(enc.ids(pairs, n, "cooccurrence"), case["ids_cooccurrence"], case["name"])

    def test_thresholds_from_class_means(self):
        self.assertEqual(enc.size_thresholds_from_class_means([8, 1, 2, 3, 4, 5, 6, 7]), [2.5, 4.5, 6.5])

    def test_vocabulary_matches_rust(self):
        self.assertEqual(enc.offsets(62), [1, 5, 67, 4163, 4171, 4175])
        self.assertEqual(enc.vocab_size(62), 4237)


if __name__ == "__main__":
    unittest.main()
