"""The body of scripts/bench-report: runs the benchmarks, writes the report."""
import argparse, datetime, json, os, platform, shutil, statistics, subprocess, sys, tempfile, time

p = argparse.ArgumentParser()
p.add_argument("--root", required=True)
p.add_argument("--build", required=True)
p.add_argument("--quick", action="store_true", help="small sizes only (a few minutes less)")
p.add_argument("--suite", action="store_true", help="also run scripts/suite (about 10 minutes)")
p.add_argument("--out", default=None)
a = p.parse_args()
bin_dir = os.path.join(a.build, "bin")
coadapt = os.path.join(bin_dir, "coadapt")
out_path = a.out or os.path.join(a.root, "docs", "performance.md")
work = tempfile.mkdtemp(prefix="coadapt-bench-")
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
lines = []


def log(msg):
    print(f"bench-report: {msg}", file=sys.stderr, flush=True)


def run(cmd, **kw):
    """Runs cmd; returns (wall seconds, stdout)."""
    t = time.perf_counter()
    r = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, **kw)
    wall = time.perf_counter() - t
    if r.returncode != 0:
        raise SystemExit(f"bench-report: {' '.join(cmd)} failed ({r.returncode}):\n{r.stderr}")
    return wall, r.stdout


def median_wall(cmd, n=5):
    return statistics.median(run(cmd)[0] for _ in range(n))


def machine():
    cpu = "?"
    try:
        for l in open("/proc/cpuinfo"):
            if l.startswith("model name"):
                cpu = l.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    commit = subprocess.run(["git", "-C", a.root, "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip() or "?"
    dirty = subprocess.run(["git", "-C", a.root, "status", "--porcelain", "--untracked-files=no"],
                           capture_output=True, text=True).stdout.strip()
    return (f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, commit {commit}"
            f"{' (with uncommitted changes)' if dirty else ''}; {os.cpu_count()} cores ({cpu}), "
            f"{mem:.0f} GiB, {platform.system()} {platform.release()}")


def square_mesh(name, h):
    with open(os.path.join(work, name + ".prm"), "w") as f:
        f.write(f"subsection Mesh\n  set initial size = {h}\nend\n")
    run([coadapt, "mesh", name + ".prm", "--out", name + ".mesh"])
    return name + ".mesh"


def linear2d(h0, H):
    return f"{H}; {h0}+2*({H}-{h0})*abs(y-0.5); 0"


def startup():
    log("start-up")
    tiny = square_mesh("tiny", 0.2)
    rows = [("coadapt --version", [coadapt, "--version"]),
            ("coadapt --help", [coadapt, "--help"]),
            ("coadapt remesh (a 50-triangle mesh)", [coadapt, "remesh", "--mesh", tiny, "--size-expr", "0.2; 0.2; 0",
                                                      "--out", "tiny-out.mesh", "--quiet"]),
            ("coadapt convert", [coadapt, "convert", tiny, "tiny.vtu"]),
            ("coadapt mesh (a problem file, read by deal.II)", [coadapt, "mesh", "tiny.prm", "--out", "t2.mesh"]),
            ("coadapt --print-parameters (deal.II)", [coadapt, "--print-parameters"]),
            ("coadapt solve, 1 cycle (deal.II, Hypre, MPI)", [coadapt, "solve", "tiny.prm", "--set", "Adaptation/cycles=1", "--quiet", "--output", "s1"])]
    lines.append("## Start-up\n")
    lines.append("Wall time of the whole process, median of 5 runs. The mesh commands run in `coadapt`, which "
                 "links only the mesh layer; the commands that read problem files or solve are handed to "
                 "`coadapt-fem` (deal.II, Hypre, MPI).\n")
    lines.append("| command | seconds |\n|---|---:|")
    for name, cmd in rows:
        lines.append(f"| `{name}` | {median_wall(cmd):.3f} |")
    lines.append("")


def shell_remesh():
    log("remesh from the shell")
    coarse = square_mesh("coarse", 0.05)
    sizes = [(5e-4, 8e-3), (1e-4, 3e-3)] if not a.quick else [(5e-4, 8e-3)]
    lines.append("## `coadapt remesh` from the shell\n")
    lines.append("The whole process (read, metric, remesh with 8 L-BFGS ACVT iterations, measure, write the mesh), "
                 f"from a {coarse} of the unit square to linear-2d(h0, H) "
                 "(`--size-expr \"H; h0+2*(H-h0)*abs(y-0.5); 0\"`). Target: ≥ 150k triangles/s.\n")
    lines.append("| h0, H | triangles | wall s | triangles/s | unit edges | quality mean / min | read / metric / remesh / measure / write s |")
    lines.append("|---|---:|---:|---:|---:|---:|---|")
    for h0, H in sizes:
        wall, out = run([coadapt, "remesh", "--mesh", coarse, "--size-expr", linear2d(h0, H), "--out", "lin.mesh",
                         "--quiet"])
        j = json.loads(out)
        t = j["times"]
        lines.append(f"| {h0:g}, {H:g} | {j['n_triangles']} | {wall:.2f} | {j['n_triangles'] / wall:,.0f} | "
                     f"{j['unit_edge_fraction']:.4f} | {j['quality_mean']:.4f} / {j['quality_min']:.3f} | "
                     f"{t['read_s']:.2f} / {t['metric_s']:.2f} / {t['remesh_s']:.2f} / {t['measure_s']:.2f} / "
                     f"{t['write_s']:.2f} |")
    lines.append("")


def find_mmg2d():
    for c in [os.environ.get("MMG2D"), shutil.which("mmg2d_O3"), shutil.which("mmg2d")]:
        if c and os.access(c, os.X_OK):
            return c
    return None


def file_workflow():
    log("file workflow (and mmg2d)")
    bg = square_mesh("bg", 0.0037)
    with open(os.path.join(work, bg)) as f:
        toks = f.read().split()
    i = toks.index("Vertices")
    n = int(toks[i + 1])
    h0, H = 5e-4, 8e-3
    with open(os.path.join(work, "bg.sol"), "w") as f:
        f.write(f"MeshVersionFormatted 2\n\nDimension 2\n\nSolAtVertices\n{n}\n1 3\n")
        for v in range(n):
            y = float(toks[i + 2 + 3 * v + 1])  # x y ref per vertex
            f.write(f"{1 / H**2!r} 0 {1 / (h0 + 2 * (H - h0) * abs(y - 0.5))**2!r}\n")
        f.write("\nEnd\n")
    mmg = find_mmg2d()
    co_cmd = [coadapt, "remesh", "--mesh", bg, "--metric", "bg.sol", "--out", "co.mesh", "--json", "co.json", "--quiet"]
    mmg_cmd = [mmg, bg, "-sol", "bg.sol", "-out", "mmg.mesh", "-hgrad", "-1", "-v", "-1"] if mmg else None
    co_t, mmg_t = [], []
    for _ in range(3):  # alternating, side by side
        co_t.append(run(co_cmd)[0])
        if mmg_cmd:
            mmg_t.append(run(mmg_cmd)[0])
    metric = f"1/{H}^2; 0; 1/({h0}+2*({H}-{h0})*abs(y-0.5))^2"
    rows = [("coadapt remesh", statistics.median(co_t), json.load(open(os.path.join(work, "co.json"))))]
    if mmg_cmd:
        _, q = run([coadapt, "quality", "--mesh", "mmg.mesh", "--metric-expr", metric])
        rows.append((f"mmg2d ({os.path.basename(mmg)}, -hgrad -1)", statistics.median(mmg_t), json.loads(q)))
    lines.append("## File to file, beside mmg2d\n")
    lines.append(f"A {n}-vertex background mesh of the unit square with a tensor `.sol` of linear-2d(5e-4, 8e-3), "
                 "remeshed to about 110k triangles; whole processes, alternating, median of 3. Quality measured by "
                 "`coadapt quality` against the analytic metric for both. Target: ≥ 2× mmg2d's speed.\n")
    lines.append("| tool | wall s | triangles | triangles/s | unit edges | quality mean / min |")
    lines.append("|---|---:|---:|---:|---:|---:|")
    for name, wall, j in rows:
        lines.append(f"| {name} | {wall:.2f} | {j['n_triangles']} | {j['n_triangles'] / wall:,.0f} | "
                     f"{j['unit_edge_fraction']:.4f} | {j['quality_mean']:.4f} / {j['quality_min']:.3f} |")
    if mmg_cmd:
        lines.append(f"\nmmg2d / coadapt wall time: **{statistics.median(mmg_t) / statistics.median(co_t):.2f}×**.")
    else:
        lines.append("\nmmg2d was not found (set MMG2D): no side-by-side figure in this run.")
    lines.append("")


def in_process():
    log("bench_remesh")
    js = os.path.join(work, "br.json")
    run([os.path.join(bin_dir, "bench_remesh"), "--sizes", "medium" if a.quick else "all", "--no-freefem", "--json", js])
    lines.append("## The remesher in-process (`bench_remesh`)\n")
    lines.append(f"`build/bin/bench_remesh --sizes {'medium' if a.quick else 'all'} --no-freefem`: the remesh call "
                 "alone, from a coarse mesh, with the measures of docs/benchmarks.md. Targets: unit edges ≥ 0.99, "
                 "quality mean ≥ 0.96, min ≥ 0.4, count within ±5 % of 2C/√3.\n")
    lines.append("| metric | h0, H | vertices | dev. from 2C/√3 | unit edges | quality mean / min | inverted | s | triangles/s |")
    lines.append("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in json.load(open(js)):
        dev = 100 * (r["n_vertices"] / r["expected_vertices"] - 1)
        lines.append(f"| {r['metric']} | {r['h0']:g}, {r['H']:g} | {r['n_vertices']} | {dev:+.1f} % | "
                     f"{r['unit_edge_fraction']:.4f} | {r['quality_mean']:.4f} / {r['quality_min']:.3f} | "
                     f"{r['inverted']} | {r['time_s']:.2f} | {r['triangles_per_s']:,.0f} |")
    lines.append("")


def foundation():
    log("bench_foundation")
    js = os.path.join(work, "bf.json")
    run([os.path.join(bin_dir, "bench_foundation"), "--repeat", "2", "--json", js])
    j = json.load(open(js))
    lines.append(f"## P1 Poisson, {j['n_dofs']:,} DoFs (`bench_foundation --repeat 2`)\n")
    lines.append("| phase | seconds |\n|---|---:|")
    rows = [("CGAL CDT + Delaunay refinement", j["cdt_s"]), ("uniform refinements", j["refine_s"]),
            ("FE set-up (deal.II triangulation, DoFs, sparsity)", j["fe_setup_s"]),
            ("assembly", j["assemble_s"]),
            (f"BoomerAMG-PCG to 1e-10, coadapt: set-up + solve ({j['coadapt_iterations']} its)",
             j["coadapt_setup_s"] + j["coadapt_solve_s"]),
            (f"the same, raw Hypre ({j['raw_iterations']} its)", j["raw_setup_s"] + j["raw_solve_s"]),
            ("exact L2 + H1 error integration", j["error_s"])]
    for name, v in rows:
        lines.append(f"| {name} | {v:.2f} |")
    lines.append(f"\ncoadapt / raw Hypre, best of 2 each: **{j['ratio']:.2f}** (target ≤ 1.2).\n")


def surface():
    log("bench_surfmesh")
    _, out = run([os.path.join(bin_dir, "bench_surfmesh")])
    rows = out.strip().splitlines()
    lines.append("## Surface meshing beside mmgs (`bench_surfmesh`)\n")
    peer = rows[0].split("peer: ", 1)[-1]
    lines.append("`build/bin/bench_surfmesh`: whole processes from the shell, peer " + peer + ". Each case "
                 "gives both meshers the same input file and the same size (mmgs: `-hsiz h -hausd 0.1`); the "
                 "chordal case gives `--chordal 1e-3` and `-hausd 1e-3`, and the size's columns do not apply "
                 "to it. " + rows[-1] + ".\n")
    header = rows[1].split()
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|---|---|" + "---:|" * (len(header) - 2))
    for r in rows[2:-1]:
        lines.append("| " + " | ".join(r.split()) + " |")
    lines.append("")


def suite():
    log("the co-adaptation suite (about 10 minutes)")
    r = subprocess.run([os.path.join(a.root, "scripts", "suite"), os.path.join(work, "suite")], cwd=a.root, env=env,
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit("bench-report: scripts/suite failed:\n" + r.stderr)
    lines.append("## The co-adaptation suite (`scripts/suite`)\n")
    lines.append(r.stdout.strip() + "\n")


lines.append("# Performance\n")
lines.append("Generated by `scripts/bench-report" + (" --quick" if a.quick else "") + (" --suite" if a.suite else "")
             + "`; do not edit by hand.\n")
lines.append(f"Run: {machine()}. Shared machines drift by tens of per cent over minutes: compare figures measured "
             "side by side in one run, as each table does.\n")
startup()
shell_remesh()
file_workflow()
in_process()
surface()
if not a.quick:
    foundation()
if a.suite:
    suite()
os.makedirs(os.path.dirname(out_path), exist_ok=True)
tmp = out_path + ".tmp"
with open(tmp, "w") as f:
    f.write("\n".join(lines) + "\n")
os.replace(tmp, out_path)
shutil.rmtree(work, ignore_errors=True)
log(f"wrote {out_path}")
