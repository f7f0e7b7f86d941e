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


def cumulative_vertices(report):
    """Cumulative vertex count after each cycle: a deterministic cost (a
    cycle's work is about linear in its vertices), free of the machine's
    timing noise."""
    total, out = 0, []
    for c in report["cycles"]:
        total += c["n_vertices"]
        out.append(total)
    return out


def vertex_ratio(co_report, eo_report):
    """Error-only's cumulative vertices over the co-adapted loop's to reach
    the same error (None when undefined): the accuracy side of the
    equal-error ratio alone."""
    return equal_error_ratio(co_report, eo_report, cumulative_vertices(co_report),
                             cumulative_vertices(eo_report))[0]


def replica_band(eo_report, replicas):
    """The spread of the vertex ratio among error-only loops that differ only
    in their AMG settings (the replicas), against the reference error-only
    loop: the same meshing and solver practice, so the spread is the
    adapted meshes' sensitivity to the solve's history. Returns (lo, hi),
    with 1 (the reference against itself) inside; None without replicas."""
    ratios = [r for r in (vertex_ratio(rep, eo_report) for rep in replicas) if r]
    if not ratios:
        return None
    return min(ratios + [1.0]), max(ratios + [1.0])
