"""scripts/sweep.py: the physical lower bound on experiment 1's settling time. No controller may beat it
(checked against real core closed-loop runs of pf_sweep_core), and it ranks plants by their authority."""
import json
import os
import subprocess
import sys
import unittest

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..")
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import sweep  # noqa: E402


def core_binary():
    for cand in (os.path.join(ROOT, ".ws", "devel", "lib", "pf_tracker", "pf_sweep_core"),):
        if os.path.exists(cand):
            return cand
    devel = os.environ.get("CMAKE_PREFIX_PATH", "").split(":")[0]
    cand = os.path.join(devel, "lib", "pf_tracker", "pf_sweep_core")
    return cand if os.path.exists(cand) else None


class Exp1BoundTest(unittest.TestCase):
    def test_less_authority_or_more_delay_never_makes_it_faster(self):
        matched = sweep.exp1_min_settle_s(1.0, 1.0, 0.1, 0.1)
        self.assertGreater(matched, 1.5)
        self.assertLess(matched, 3.2)
        for weaker in ((0.7, 1.0, 0.1, 0.1), (1.0, 0.7, 0.1, 0.1), (1.0, 1.0, 0.2, 0.1), (1.0, 1.0, 0.1, 0.15)):
            self.assertGreater(sweep.exp1_min_settle_s(*weaker), matched, weaker)
        self.assertLess(sweep.exp1_min_settle_s(1.3, 1.3, 0.1, 0.05), matched)
        # half the authority (drag and gain both x0.7): beyond the 3.2 s goal whatever the controller
        self.assertGreater(sweep.exp1_min_settle_s(0.7, 0.7, 0.1, 0.75 * 0.05), 3.2)

    def test_no_controller_run_beats_the_bound(self):
        binary = core_binary()
        if binary is None:
            self.fail("pf_sweep_core not built (make build)")
        plants = [(1.0, 1.0, 0.1, 0.1), (1.3, 1.3, 0.1, 0.05), (0.7, 1.3, 0.1, 0.05), (1.3, 0.7, 0.2, 0.1)]
        lines = "".join("%d 1 model %g %g %g %g 0 0 0 1\n" % ((i,) + p) for i, p in enumerate(plants))
        out = subprocess.run([binary, os.path.join(ROOT, "config", "scenarios")], input=lines, capture_output=True,
                             text=True, check=True).stdout
        records = [json.loads(l) for l in out.splitlines() if l.strip()]
        self.assertEqual(len(records), len(plants))
        for r, p in zip(records, plants):
            # on the tilt limit the run ended with (`model` raises it on a weak airframe after its flight)
            bound = sweep.exp1_min_settle_s(*p, r["euler_angle_max_rad"])
            self.assertGreater(r["settling_time_s"], 0.0, p)
            self.assertGreaterEqual(r["settling_time_s"], bound, "run %s settled in %.3f s, bound %.3f s" %
                                    (p, r["settling_time_s"], bound))


if __name__ == "__main__":
    unittest.main()
