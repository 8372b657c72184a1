#!/usr/bin/python3
"""pyre inside Blender: the add-on's pyre engine against `pyre render`, and Cycles.

Run by `scripts/bench.sh blender [options]` (builds pyre and libpyre.so first). On the
default scene's frame 24 (simulated once into the work folder) at --width x --height
(1920 x 1080) through the camera of scripts/demo.sh:

- `pyre render` (load + march, from its own report) and the pyre engine's render() inside
  Blender (the add-on installed from a zip into a temporary user folder, the frame
  imported with it): medians of --repeat interleaved runs; the ratio engine / pyre
  render (target <= 1.3);
- Cycles (CPU, no denoising, pixel filter 0.01 px) at 1, 2, 4, ... samples until its mean
  relative error against `pyre render` at a 1/4-voxel step (over pixels above 1 % of
  the peak) is <= 2 %: its time and error beside the engine's.
Blender's side is tests/blender/cycles_vs_pyre.py, the test's own driver.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DRIVER = os.path.join(ROOT, "tests", "blender", "cycles_vs_pyre.py")
EYE, LOOK_AT, FOV = "0.5,0.9,2.6", "0.5,0.8,0.5", "50"


def run(cmd, what, env=None):
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        sys.exit(f"bench blender: {what} failed (exit {proc.returncode}):\n{proc.stdout[-2000:]}{proc.stderr[-2000:]}")
    return proc.stdout + proc.stderr


def pyre_render(args, frame, out, step=None):
    cmd = [args.pyre_binary, "render", frame, "-o", out, "--width", str(args.width), "--height", str(args.height),
           "--eye", EYE, "--look-at", LOOK_AT, "--fov", FOV] + (["--step", repr(step)] if step else [])
    text = run(cmd, "pyre render", dict(os.environ, OMP_WAIT_POLICY="passive"))
    m = re.search(r"load ([0-9.]+) s, march ([0-9.]+) s", text)
    if not m:
        sys.exit(f"bench blender: pyre render printed no timing:\n{text}")
    return float(m.group(1)) + float(m.group(2))


def blender(args, work, addon_zip, frame, reference, engine, samples):
    user = tempfile.mkdtemp(prefix="user_", dir=work)
    env = dict(os.environ, BLENDER_USER_SCRIPTS=os.path.join(user, "scripts"),
               BLENDER_USER_CONFIG=os.path.join(user, "config"), PYRE_LIBRARY=args.library, OMP_WAIT_POLICY="passive")
    cmd = ["blender", "-b", "--factory-startup", "-noaudio", "--python", DRIVER, "--", addon_zip, frame, reference,
           work, EYE, LOOK_AT, FOV, str(args.width), str(args.height), str(samples), engine]
    text = run(cmd, f"Blender ({engine})", env)
    for line in text.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    sys.exit(f"bench blender: Blender ({engine}) printed no result:\n{text[-2000:]}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pyre-binary", required=True)
    p.add_argument("--library", required=True, help="libpyre.so")
    p.add_argument("--work", required=True)
    p.add_argument("--width", type=int, default=1920)
    p.add_argument("--height", type=int, default=1080)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--max-samples", type=int, default=64)
    args = p.parse_args()
    os.makedirs(args.work, exist_ok=True)
    work = os.path.abspath(args.work)
    frame = os.path.join(work, "sim", "fire.0024.vdb")
    if not os.path.exists(frame):
        run([args.pyre_binary, "-q", "simulate", "-o", os.path.join(work, "sim"), "--frames", "24-24"], "pyre simulate")
    addon_zip = os.path.join(work, "pyre_blender.zip")
    run(["cmake", "-E", "chdir", os.path.join(ROOT, "plugin", "blender"), "cmake", "-E", "tar", "cf", addon_zip,
         "--format=zip", "pyre_blender"], "zipping the add-on")
    plain = os.path.join(work, "pyre.exr")
    fine = os.path.join(work, "pyre_quarter_voxel.exr")

    print(f"# pyre in Blender 3.4: default scene frame 24, {args.width}x{args.height}, camera of scripts/demo.sh, "
          f"median of {args.repeat}")
    pyre_s, engine_s, engine_err = [], [], []
    for _ in range(args.repeat):  # interleaved
        pyre_s.append(pyre_render(args, frame, plain))
        r = blender(args, work, addon_zip, frame, plain, "PYRE", 1)
        engine_s.append(r["engine_render_s"])
        engine_err.append(r["max_relative_error"])
    print(f"pyre render (load + march)   {statistics.median(pyre_s):8.3f} s   runs {['%.3f' % v for v in pyre_s]}")
    print(f"pyre engine render()         {statistics.median(engine_s):8.3f} s   runs {['%.3f' % v for v in engine_s]}"
          f"   largest relative difference from pyre render {max(engine_err):.2e}")
    ratio = statistics.median(engine_s) / statistics.median(pyre_s)
    print(f"ratio: engine / pyre render = {ratio:.2f} (target <= 1.3)")

    pyre_render(args, frame, fine, step=0.25 / 64.0)
    samples, cycles = 1, None
    while samples <= args.max_samples:
        r = blender(args, work, addon_zip, frame, fine, "CYCLES", samples)
        print(f"Cycles {samples:3d} samples          {r['render_s']:8.3f} s   mean relative error "
              f"{100 * r['mean_relative_error']:.2f} % ({100 * r['mean_relative_error_off_floor']:.3f} % off the floor)")
        if r["mean_relative_error"] <= 0.02:
            cycles = (samples, r)
            break
        samples *= 2
    summary = {"width": args.width, "height": args.height, "pyre_render_s": statistics.median(pyre_s),
               "engine_render_s": statistics.median(engine_s), "engine_over_pyre": ratio}
    if cycles:
        s, r = cycles
        print(f"Cycles reaches <= 2 % at {s} samples: {r['render_s']:.2f} s, "
              f"{r['render_s'] / statistics.median(engine_s):.1f}x the pyre engine's render()")
        summary.update({"cycles_samples": s, "cycles_render_s": r["render_s"],
                        "cycles_mean_relative_error": r["mean_relative_error"]})
    else:
        print(f"Cycles did not reach 2 % within {args.max_samples} samples")
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
