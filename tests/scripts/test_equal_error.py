"""Tests of scripts/equal_error.py: the equal-error interpolation that
scripts/suite (seconds) and scripts/suite-work (instructions) report."""
import os
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "scripts"))
import equal_error  # noqa: E402


def report(norm, errors_l2, errors_h1=None, estimates=None, vertices=None):
    cycles = []
    for k, e in enumerate(errors_l2):
        cycles.append({"error_L2": e, "error_H1": None if errors_h1 is None else errors_h1[k],
                       "estimate": None if estimates is None else estimates[k],
                       "n_vertices": 1000 * 2 ** k if vertices is None else vertices[k]})
    return {"parameters": {"Adaptation/norm": norm}, "cycles": cycles}


class TimeTo(unittest.TestCase):
    def test_log_log_interpolation_between_cycles(self):
        # error ∝ cost^-1 between the cycles: the target's cost is exact.
        errors, costs = [1.0, 0.1, 0.01], [1.0, 10.0, 100.0]
        self.assertAlmostEqual(equal_error.time_to(errors, costs, 0.05), 20.0, places=9)
        self.assertAlmostEqual(equal_error.time_to(errors, costs, 0.01), 100.0, places=9)

    def test_a_target_never_reached_is_none(self):
        self.assertIsNone(equal_error.time_to([1.0, 0.5], [1.0, 2.0], 0.1))

    def test_cycle_zero_does_not_count(self):
        # Cycle 0 (the same initial mesh in both loops) below the target:
        # the first adapted cycle's cost, not an extrapolation before it.
        self.assertEqual(equal_error.time_to([0.01, 0.005], [3.0, 6.0], 0.02), 6.0)


class Ratio(unittest.TestCase):
    def test_the_same_loop_twice_is_one(self):
        r = report("L2", [1e-2, 5e-3, 2.5e-3])
        ratio, name = equal_error.equal_error_ratio(r, r, [1, 2, 4], [1, 2, 4])
        self.assertEqual(name, "L2")
        self.assertAlmostEqual(ratio, 1.0, places=12)

    def test_a_loop_that_reaches_the_error_at_half_the_cost(self):
        co = report("L2", [1e-2, 5e-3, 2.5e-3])
        eo = report("L2", [1e-2, 5e-3, 2.5e-3])
        ratio, _ = equal_error.equal_error_ratio(co, eo, [0.5, 1, 2], [1, 2, 4])
        self.assertAlmostEqual(ratio, 2.0, places=12)

    def test_the_target_is_the_larger_final_error(self):
        # The co-adapted loop ends at a larger error, which error-only passes
        # between its last two cycles: error-only's cost there, interpolated.
        co = report("H1", [1, 1], errors_h1=[0.4, 0.2])
        eo = report("H1", [1, 1], errors_h1=[0.4, 0.1])
        ratio, name = equal_error.equal_error_ratio(co, eo, [1, 4], [1, 4])
        self.assertEqual(name, "H1")
        # eo: error 0.4 → 0.1 over cost 1 → 4 (slope -1): 0.2 at cost 2.
        self.assertAlmostEqual(ratio, 2.0 / 4.0, places=12)

    def test_without_an_exact_solution_the_estimate(self):
        co = report("L2", [None, None], estimates=[1.0, 0.5])
        _, name = equal_error.equal_error_ratio(co, co, [1, 2], [1, 2])
        self.assertEqual(name, "est.")


class Vertices(unittest.TestCase):
    def test_the_vertex_ratio_counts_cumulative_vertices(self):
        # The same counts, co-adapted errors a cycle ahead: error-only needs
        # 1000 + 2000 + 4000 cumulative vertices for what the co-adapted loop
        # reaches at 1000 + 2000.
        co = report("L2", [1e-2, 2.5e-3, 1e-3])
        eo = report("L2", [1e-2, 5e-3, 2.5e-3])
        self.assertEqual(equal_error.cumulative_vertices(co), [1000, 3000, 7000])
        self.assertAlmostEqual(equal_error.vertex_ratio(co, eo), 7000 / 3000, places=12)

    def test_the_replica_band_holds_one_and_the_replicas(self):
        eo = report("L2", [1e-2, 5e-3, 2.5e-3])
        better = report("L2", [1e-2, 4e-3, 2.5e-3 * 0.9])
        worse = report("L2", [1e-2, 6e-3, 2.5e-3 * 1.1])
        lo, hi = equal_error.replica_band(eo, [better, worse])
        self.assertLess(lo, 1.0)
        self.assertGreater(hi, 1.0)
        self.assertAlmostEqual(lo, equal_error.vertex_ratio(worse, eo), places=12)
        self.assertAlmostEqual(hi, equal_error.vertex_ratio(better, eo), places=12)
        self.assertEqual(equal_error.replica_band(eo, [eo]), (1.0, 1.0))
        self.assertIsNone(equal_error.replica_band(eo, []))


if __name__ == "__main__":
    unittest.main()
