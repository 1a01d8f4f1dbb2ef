#!/usr/bin/env python3
"""Paired comparison of two bccray builds: pipeline_ms and render_ms of every scheme, unshaded and
shaded (docs/building.md: what the shader build rules cost at run time).

    tools/compare_builds.py OLD/bccray NEW/bccray [--rounds 5] [--size 256x256] [--res 64]
        [--schemes a,b] [--shadings none,phong] [--args "--mode mip"] [--scene FILE.json] [--out FILE.md]

Each round renders every configuration once with each binary, in alternating order, with the
pipeline cache off (--no-cache), so pipeline_ms is a fresh lavapipe compile. The ratio NEW/OLD is
taken per round (paired), and the table gives the median ratio over the rounds and both binaries'
median times. Both binaries must render the same image (the PNGs are compared byte for byte).
The scene is ML at --res unless --scene names a scene file (e.g. examples/colin27-cc.json); the
grid, scheme, size and shading flags override the file's.
"""
import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import os

CC = ["trilinear", "nearest", "bilinear", "bilinear-mid", "catmull-rom", "bspline"]
BCC = ["sheared", "nearest", "bilinear", "bilinear-mid", "trilinear", "barycentric", "radial-bspline",
       "box-spline", "box-spline-qi"]


def render(exe, grid, interp, shading, args, png):
    scene = ["--scene", args.scene] if args.scene else ["--synth", "ml", "--res", str(args.res)]
    cmd = [exe, "render"] + scene + ["--grid", grid, "--interp", interp,
           "--size", args.size, "--shading", shading, "--no-cache", "--stats", "--repeat", str(args.repeat),
           "-o", png] + args.args.split()
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"compare_builds: {' '.join(cmd)} failed: {out.stderr.strip()}")
    stats = json.loads(out.stdout.strip().splitlines()[-1])
    with open(png, "rb") as f:
        return stats["pipeline_ms"], stats["render_ms"], f.read()


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("old")
    p.add_argument("new")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--repeat", type=int, default=3, help="timed renders per run (render_ms is their median)")
    p.add_argument("--size", default="256x256")
    p.add_argument("--res", type=int, default=64)
    p.add_argument("--schemes", default="", help="grid:interp,... (default: every scheme)")
    p.add_argument("--shadings", default="none,phong", help="shading models to compare")
    p.add_argument("--args", default="", help="more render flags for every run (e.g. \"--mode mip\")")
    p.add_argument("--scene", default="", help="a scene file to render instead of ML at --res")
    p.add_argument("--out", default="")
    p.add_argument("--images-may-differ", action="store_true",
                   help="time a change that is meant to change the images (they are then only reported)")
    args = p.parse_args()
    configs = [("cc", s) for s in CC] + [("bcc", s) for s in BCC]
    if args.schemes:
        configs = [tuple(c.split(":")) for c in args.schemes.split(",")]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for grid, interp in configs:
            for shading in args.shadings.split(","):
                samples = {"old": [], "new": []}
                for r in range(args.rounds):
                    order = ("old", "new") if r % 2 == 0 else ("new", "old")
                    for which in order:
                        exe = args.old if which == "old" else args.new
                        samples[which].append(render(exe, grid, interp, shading, args,
                                                     os.path.join(tmp, which + ".png")))
                    if samples["old"][-1][2] != samples["new"][-1][2]:
                        if not args.images_may_differ:
                            sys.exit(f"compare_builds: {grid} {interp} {shading}: the images differ")
                        if r == 0:
                            print(f"compare_builds: {grid} {interp} {shading}: the images differ (allowed)")
                pr = [n[0] / o[0] for o, n in zip(samples["old"], samples["new"])]
                rr = [n[1] / o[1] for o, n in zip(samples["old"], samples["new"])]
                med = lambda w, i: statistics.median(s[i] for s in samples[w])
                row = (grid, interp, shading, med("old", 0), med("new", 0), statistics.median(pr),
                       med("old", 1), med("new", 1), statistics.median(rr))
                rows.append(row)
                print("%-4s %-15s %-6s pipeline %8.1f -> %8.1f ms (x%.3f)  render %8.1f -> %8.1f ms (x%.3f)" % row,
                      flush=True)
    lines = ["| grid | scheme | shading | pipeline_ms old | new | ratio | render_ms old | new | ratio |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append("| %s | %s | %s | %.1f | %.1f | %.3f | %.1f | %.1f | %.3f |" % r)
    pr = [r[5] for r in rows]
    rr = [r[8] for r in rows]
    lines.append("")
    lines.append("pipeline ratio: median %.3f, max %.3f; render ratio: median %.3f, max %.3f (%d rounds, %s, %s)"
                 % (statistics.median(pr), max(pr), statistics.median(rr), max(rr), args.rounds, args.size,
                    args.scene or "ML %d" % args.res))
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
