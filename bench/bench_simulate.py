#!/usr/bin/python3
"""pyre's fire solver against Blender's (Mantaflow), measured in the same run.

Run by `scripts/bench.sh simulate [options]` (builds bench_simulate and pyre first).
Both sides simulate the same box (cells, cell size) at the same frame rate with a
sphere burner near the floor; both are timed without file output (the peer writes
none). Printed: wall seconds per simulated second, the ratio, peak memory, each side's
CFL number, sub-steps per frame and pressure tolerance; then pyre with output
(`pyre simulate`: emission baked and VDBs written), pyre with scalar up-resolution 2,
and pyre's MGPCG iterations at 32, 64 and 128 cells across. Medians over --repeat runs.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PEER_SCRIPT = os.path.join(ROOT, "bench", "peers", "mantaflow_fire.py")
# Mantaflow's solvePressure defaults, which Blender 3.4's smoke script does not
# override: CG to a max-norm residual of 1e-3 (absolute), at most 1.5 x cells iterations.
PEER_PRESSURE_TOLERANCE = "1e-3 (max-norm residual, absolute; Mantaflow default)"


def last_json(text, what):
    for line in reversed(text.strip().splitlines()):
        line = line.strip()
        if line.startswith("{"):
            return json.loads(line)
    sys.exit(f"bench simulate: {what} printed no result:\n{text[-2000:]}")


def run(cmd, what, env=None):
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        sys.exit(f"bench simulate: {what} failed (exit {proc.returncode}):\n{proc.stdout[-2000:]}{proc.stderr[-2000:]}")
    return proc.stdout + proc.stderr


def pyre_env(threads):
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = str(threads)
    env.setdefault("OMP_WAIT_POLICY", "passive")
    return env


def bench_pyre(args, cells, frames, upres=1):
    cmd = [args.bench_binary, "--cells", *map(str, cells), "--dx", repr(args.dx), "--fps", repr(args.fps),
           "--frames", str(frames), "--upres", str(upres),
           "--cfl", repr(args.cfl), "--pressure-tolerance", repr(args.pressure_tolerance)]
    return last_json(run(cmd, "bench_simulate", pyre_env(args.threads)), "bench_simulate")


def bench_peer(args, cells, frames, dx):
    cmd = ["blender", "-b", "--factory-startup", "-noaudio", "--python", PEER_SCRIPT, "--",
           *map(str, cells), str(frames), str(int(args.fps)), repr(dx)]
    return last_json(run(cmd, "blender (Mantaflow)"), "the Mantaflow peer")


def bench_pyre_with_output(args, cells, frames):
    work = tempfile.mkdtemp(prefix="pyre_bench_simulate_")
    try:
        scene = os.path.join(work, "bench.toml")
        run([args.bench_binary, "--cells", *map(str, cells), "--dx", repr(args.dx), "--fps", repr(args.fps),
             "--frames", str(frames), "--cfl", repr(args.cfl), "--pressure-tolerance", repr(args.pressure_tolerance),
             "--write-scene", scene], "bench_simulate --write-scene")
        out = os.path.join(work, "out")
        t0 = time.perf_counter()
        run([args.pyre_binary, "-q", "--threads", str(args.threads), "simulate", scene, "-o", out],
            "pyre simulate", pyre_env(args.threads))
        wall = time.perf_counter() - t0
        size = sum(os.path.getsize(os.path.join(out, f)) for f in os.listdir(out) if f.endswith(".vdb"))
        return {"wall_s": wall, "s_per_sim_second": wall / (frames / args.fps), "MiB_per_frame": size / frames / 2**20}
    finally:
        shutil.rmtree(work, ignore_errors=True)


def median_of(runs, key):
    return statistics.median(r[key] for r in runs)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bench-binary", required=True, help="path of bench_simulate")
    p.add_argument("--pyre-binary", required=True, help="path of pyre")
    p.add_argument("--cells", type=int, nargs=3, default=[64, 128, 64], metavar=("NX", "NY", "NZ"))
    p.add_argument("--dx", type=float, default=1.0 / 32, help="cell size in metres (default 1/32)")
    p.add_argument("--fps", type=float, default=24.0)
    p.add_argument("--frames", type=int, default=24, help="frames of the side-by-side comparison")
    p.add_argument("--extra-frames", type=int, default=8,
                   help="frames of the with-output and up-res runs (default 8)")
    p.add_argument("--sweep-frames", type=int, default=2, help="frames per MGPCG sweep size (default 2)")
    p.add_argument("--sweep", type=int, nargs="*", default=[32, 64, 128],
                   help="cells across for the MGPCG sweep (N x 2N x N, same 2 x 4 x 2 m box)")
    p.add_argument("--cfl", type=float, default=4.0,
                   help="pyre's CFL number (default 4, the peer's: Blender's domain default)")
    p.add_argument("--pressure-tolerance", type=float, default=1e-4,
                   help="pyre's MGPCG relative residual (default 1e-4; the peer stops at 1e-3 absolute)")
    p.add_argument("--repeat", type=int, default=3, help="runs per side, interleaved; medians are reported (default 3)")
    p.add_argument("--threads", type=int, default=os.cpu_count())
    p.add_argument("--skip-peer", action="store_true")
    args = p.parse_args()

    if not args.skip_peer and shutil.which("blender") is None:
        print("bench simulate: blender not found: installing the benchmark peers", file=sys.stderr)
        subprocess.run([os.path.join(ROOT, "scripts", "install-deps.sh"), "--bench"], check=True)

    cells = args.cells
    print(f"# pyre vs Mantaflow (Blender): {cells[0]}x{cells[1]}x{cells[2]} cells, dx = {args.dx:.6g} m, "
          f"{args.fps:g} fps, {args.frames} frames, {args.threads} threads, median of {args.repeat}")
    # Interleaved (pyre, peer, pyre, peer, ...) so that a change in machine load
    # between runs biases neither side.
    pyre_runs, peer_runs = [], []
    for _ in range(args.repeat):
        pyre_runs.append(bench_pyre(args, cells, args.frames))
        if not args.skip_peer:
            peer_runs.append(bench_peer(args, cells, args.frames, args.dx))
    # Blender's own footprint (start-up, Python, empty scene) for reading its peak memory.
    peer_base = None if args.skip_peer else bench_peer(args, [8, 16, 8], 1, args.dx * 8)

    pyre_s = median_of(pyre_runs, "s_per_sim_second")
    r = pyre_runs[0]
    rows = [("pyre", pyre_s, median_of(pyre_runs, "s_per_frame"), f"{r['cfl']:g}",
             f"{median_of(pyre_runs, 'substeps_per_frame'):.2f}", f"{r['pressure_tolerance']:g} (relative residual)",
             f"{max(x['peak_rss_MiB'] for x in pyre_runs):.0f}")]
    summary = {"cells": cells, "dx_m": args.dx, "fps": args.fps, "frames": args.frames,
               "pyre_s_per_sim_second": pyre_s}
    if peer_runs:
        peer_s = median_of(peer_runs, "s_per_sim_second")
        q = peer_runs[0]
        rows.append(("mantaflow", peer_s, median_of(peer_runs, "s_per_frame"), f"{q['cfl']:g}",
                     f"adaptive {q['timesteps_min']}-{q['timesteps_max']}", PEER_PRESSURE_TOLERANCE,
                     f"{max(x['peak_rss_MiB'] for x in peer_runs):.0f} (Blender alone: {peer_base['peak_rss_MiB']:.0f})"))
        summary.update({"mantaflow_s_per_sim_second": peer_s, "speedup_vs_mantaflow": peer_s / pyre_s,
                        "mantaflow_cells": q["cells"]})
    print(f"{'solver':<10} {'s/sim s':>9} {'s/frame':>8} {'CFL':>4}  {'sub-steps/frame':<16} "
          f"{'pressure tolerance':<52} peak MiB")
    for name, s, f, cfl, sub, tol, mem in rows:
        print(f"{name:<10} {s:>9.2f} {f:>8.3f} {cfl:>4}  {sub:<16} {tol:<52} {mem}")
    if peer_runs:
        ratio = summary["speedup_vs_mantaflow"]
        print(f"ratio: Mantaflow / pyre wall time = {ratio:.2f} "
              f"({'pyre faster' if ratio >= 1 else 'pyre slower'}; target >= 4)")
    print(f"pyre MGPCG iterations: max {max(x['mgpcg_iterations_max'] for x in pyre_runs)}, "
          f"mean of per-frame max {median_of(pyre_runs, 'mgpcg_iterations_mean_of_frame_max'):.1f}")

    # The same first frames of the comparison runs, without output, as the baseline.
    n = min(args.extra_frames, args.frames)
    base = statistics.median(sum(x["frame_wall_s"][:n]) for x in pyre_runs) / (n / args.fps)
    with_output = bench_pyre_with_output(args, cells, n)
    upres = bench_pyre(args, cells, n, upres=2)
    print(f"pyre, first {n} frames: no output {base:.2f} s/sim s; with output (`pyre simulate`: start-up, "
          f"emission baked, VDBs written) {with_output['s_per_sim_second']:.2f} s/sim s "
          f"({with_output['MiB_per_frame']:.1f} MiB/frame); scalar up-res 2 ({cells[0]*2}x{cells[1]*2}x{cells[2]*2} "
          f"scalars, no output) {upres['s_per_sim_second']:.2f} s/sim s, peak {upres['peak_rss_MiB']:.0f} MiB")
    summary.update({"pyre_first_frames": n, "pyre_first_frames_s_per_sim_second": base,
                    "pyre_with_output_s_per_sim_second": with_output["s_per_sim_second"],
                    "pyre_upres2_s_per_sim_second": upres["s_per_sim_second"]})

    sweep = []
    for n in args.sweep:
        dx = 2.0 / n  # the same 2 x 4 x 2 m box at every resolution
        res = last_json(run([args.bench_binary, "--cells", str(n), str(2 * n), str(n), "--dx", repr(dx),
                             "--fps", repr(args.fps), "--frames", str(args.sweep_frames)],
                            "bench_simulate sweep", pyre_env(args.threads)), "bench_simulate sweep")
        sweep.append({"cells_across": n, "iterations_max": res["mgpcg_iterations_max"],
                      "iterations_mean": res["mgpcg_iterations_mean_of_frame_max"],
                      "residual_max": res["pressure_residual_max"], "s_per_frame": res["s_per_frame"]})
        print(f"MGPCG at {n}x{2*n}x{n} ({args.sweep_frames} frames): {res['mgpcg_iterations_max']} iterations max "
              f"(mean of per-frame max {res['mgpcg_iterations_mean_of_frame_max']:.1f}), residual <= "
              f"{res['pressure_residual_max']:.2g}, {res['s_per_frame']:.2f} s/frame")
    summary["mgpcg_sweep"] = sweep
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
