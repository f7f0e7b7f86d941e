"""Equal-error comparison of two adaptive loops (co-adapted and error-only),
shared by scripts/suite (seconds) and scripts/suite-work (instructions)."""
import math


def adapt_error(report):
    """Per cycle, the error in the adaptation norm (L2 or H1; the estimate
    without an exact solution), and its name."""
    norm = report["parameters"].get("Adaptation/norm", "L2")
    key = "error_H1" if norm == "H1" else "error_L2"
    if report["cycles"][-1][key] is None:
        return [c["estimate"] for c in report["cycles"]], "est."
    return [c[key] for c in report["cycles"]], ("H1" if norm == "H1" else "L2")


def time_to(errors, costs, target):
    """Cumulative cost (seconds, instructions) at which a loop's error first
    reaches `target` from cycle 1 on (cycle 0, the initial mesh, is the same
    in both loops), log-log interpolated between cycles (None if it never
    does)."""
    for k in range(1, len(errors)):
        if errors[k] <= target:
            e0, e1 = errors[k - 1], errors[k]
            if e0 <= target or e0 == e1:
                return costs[k]
            w = (math.log(e0) - math.log(target)) / (math.log(e0) - math.log(e1))
            return math.exp((1 - w) * math.log(costs[k - 1]) + w * math.log(costs[k]))
    return None


def equal_error_ratio(co_report, eo_report, co_costs, eo_costs):
    """Error-only's cumulative cost over the co-adapted loop's to reach the
    same error: the larger of the two final errors in the adaptation norm,
    which both loops reach. Returns (ratio or None, norm name)."""
    (ec, name), (ee, _) = adapt_error(co_report), adapt_error(eo_report)
    target = max(ec[-1], ee[-1])
    tc, te = time_to(ec, co_costs, target), time_to(ee, eo_costs, target)
    return (te / tc if tc and te else None), name
