"""Peer comparison's report and images (tools/peer_vtk.py): reading, scaling down and comparing the
renderers' PNGs through VTK, and writing peer.md and peer.json."""

import json
import math
import os

def read_rgb(path):
    """(width, height, bytes of RGB rows) of a PNG, through VTK's reader (no numpy needed)."""
    from vtkmodules.vtkIOImage import vtkPNGReader
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    arr = img.GetPointData().GetScalars()
    nc = arr.GetNumberOfComponents()
    data = bytes(memoryview(arr).cast("B"))
    if nc == 3:
        return w, h, data
    out = bytearray(w * h * 3)
    for c in range(3):
        out[c::3] = data[c::nc]
    return w, h, bytes(out)


THUMBNAIL = 256  # the kept images' longer side, at most (the differences use the full images)


def save_thumbnail(src, dst, longest):
    """src's RGB, scaled down by an integer factor (vtkImageResize, antialiased) so that its longer
    side is at most `longest`, to dst."""
    from vtkmodules.vtkImagingCore import vtkImageExtractComponents, vtkImageResize
    from vtkmodules.vtkIOImage import vtkPNGReader
    r = vtkPNGReader()
    r.SetFileName(src)
    r.Update()
    w, h, _ = r.GetOutput().GetDimensions()
    rgb = vtkImageExtractComponents()
    rgb.SetInputConnection(r.GetOutputPort())
    rgb.SetComponents(0, 1, 2)
    last = rgb
    f = max(1, -(-max(w, h) // longest))
    if f > 1:
        last = vtkImageResize()
        last.SetInputConnection(rgb.GetOutputPort())
        last.SetResizeMethodToOutputDimensions()
        last.SetOutputDimensions(w // f, h // f, 1)
        last.InterpolateOn()
        last.BorderOff()
    write_png(last.GetOutputPort(), dst)


def write_png(port, path):
    """The image at a VTK output port, as a PNG."""
    from vtkmodules.vtkIOImage import vtkPNGWriter
    w = vtkPNGWriter()
    w.SetFileName(path)
    w.SetInputConnection(port)
    w.Write()


def image_difference(a_path, b_path):
    wa, ha, a = read_rgb(a_path)
    wb, hb, b = read_rgb(b_path)
    if (wa, ha) != (wb, hb):
        return None
    sq = sum((x - y) * (x - y) for x, y in zip(a, b))
    ab = sum(abs(x - y) for x, y in zip(a, b))
    n = len(a)
    # pixels (any channel) differing by more than 16 of 255
    big = 0
    for i in range(0, n, 3):
        if max(abs(a[i] - b[i]), abs(a[i + 1] - b[i + 1]), abs(a[i + 2] - b[i + 2])) > 16:
            big += 1
    mean_a, mean_b = sum(a) / n, sum(b) / n
    return {"rmse": math.sqrt(sq / n), "mean_abs": ab / n, "share_over_16": big / (n // 3),
            "mean_level_a": mean_a, "mean_level_b": mean_b}


def fmt_s(x):
    return f"{x:.3f}"


def scene_json(sc):
    v = sc["vtk"]["fixedpoint"]
    return {"name": sc["name"], "title": sc["title"], "tf": sc["tf"], "shading": sc["shading"],
            "camera": sc["camera"], "vtk_camera": v.camera, "step_voxels": sc["step"],
            "sample_distance_world": v.sample_distance, "opacity_unit_distance": v.unit,
            "ert": sc["ert"], "background": sc["background"], "size": sc["size"], "volume": v.info,
            "box": sc["box"]}


def write_report(args, env, scenes, configs, kept, schemes):
    out_json = {"environment": env, "scenes": [scene_json(s) for s in scenes], "results": []}
    for c in configs:
        row = {k: v for k, v in c.items() if k not in ("scene",)}
        row["scene"] = c["scene"]["name"]
        row["shading"] = "phong" if c["shaded"] else "none"
        if "command" in row:
            row["command"] = " ".join(row["command"])
        out_json["results"].append(row)
    with open(os.path.join(args.out, "peer.json"), "w") as fh:
        json.dump(out_json, fh, indent=1)
        fh.write("\n")

    L = []
    L.append("# Peer comparison: bccray and VTK's volume ray casters")
    L.append("")
    L.append(f"`tools/peer_vtk.py --rounds {args.rounds} --repeat {args.repeat}` on {env['date']}: "
             f"{env['bccray']} (`{env['bccray_path']}`, built {env['bccray_mtime']}"
             f"{'; ' + args.note if args.note else ''}) on Vulkan `{next((c['rounds'][0]['stats']['device'] for c in configs if c['renderer'] == 'bccray'), '?')}`; "
             f"VTK {env['vtk']} (Debian python3-vtk9), vtkFixedPointVolumeRayCastMapper with "
             f"{env['vtk_threads']} threads (its default: all {env['cpus']} cores), OpenGL `{env['gl_renderer']}` "
             f"(Xvfb); {env['duration_s'] / 60:.1f} min, load average {env['loadavg_start'][0]:.2f} at the start and "
             f"{env['loadavg_end'][0]:.2f} at the end. Method and caveats: "
             f"[docs/benchmarks.md](../../benchmarks.md#peer-comparison).")
    L.append("")
    if env.get("gpu_note"):
        L.append(env["gpu_note"])
        L.append("")
    L.append(f"Times in seconds per {scenes[0]['size'][0]}×{scenes[0]['size'][1]} frame: VTK, wall time of `Render()`; bccray, `render_ms` (GPU "
             "timestamps of the dispatch). Median over rounds of each round's median of "
             f"{args.repeat}; min–max over all renders; × VTK: median over rounds of the paired ratio "
             "to VTK FixedPoint on the same scene and shading (below 1: faster); fastest × VTK: the "
             "ratio of the two fastest renders (load from outside the run only adds time, and slows "
             "VTK's threads more than lavapipe's). RMSE: the 8-bit RGB image against VTK FixedPoint's "
             "(0–255).")
    L.append("")
    L.append("| scene | shading | renderer / scheme | median s | min–max s | × VTK FixedPoint | fastest × VTK | RMSE vs VTK | bccray command s |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    for c in configs:
        d = c.get("diff_to_vtk_fixedpoint")
        L.append(f"| {c['scene']['title']} | {'Phong' if c['shaded'] else 'none'} | {c['label']} | "
                 f"{fmt_s(c['median_s'])} | {fmt_s(c['min_s'])}–{fmt_s(c['max_s'])} | "
                 f"{c['ratio_to_vtk_fixedpoint']:.2f} | {c['fastest_ratio_to_vtk_fixedpoint']:.2f} | "
                 f"{'—' if d is None else format(d['rmse'], '.1f')} | "
                 f"{fmt_s(c['command_wall_s']) if 'command_wall_s' in c else '—'} |")
    L.append("")
    L.append("bccray command s: the wall time of the whole `bccray render` (process start, volume load and, "
             "for BCC, resampling, pipeline, upload, warm-up and the timed renders), for context. "
             "VTK's own cast time (`GetTimeToDraw()`, median): " +
             "; ".join(f"{c['scene']['name']} {'Phong' if c['shaded'] else 'none'} {c['cast_median_s']:.3f} s"
                       for c in configs if c["renderer"] == "vtk" and c["kind"] == "fixedpoint") +
             (" — each timed `Render()` recasts every ray." if all(
                 c["cast_median_s"] >= 0.5 * c["median_s"] for c in configs
                 if c["renderer"] == "vtk" and c["kind"] == "fixedpoint")
              else " — WARNING: below half the Render() time; the timed frames may not all be recasts."))
    L.append("")
    L.append("## Scenes")
    L.append("")
    for sc in scenes:
        v = sc["vtk"]["fixedpoint"]
        cam, sh = sc["camera"], sc["shading"]

        def vec(xs, f="{:.3f}"):
            return "(" + ", ".join(f.format(x) for x in xs) + ")"
        if sc["ert"] >= 1:
            ert = "off in bccray (`--ert 1`); VTK's fixed 0.992 is never reached"
        else:
            ert = "{:g} in bccray, 0.992 (fixed) in VTK".format(sc["ert"])
        dims = "×".join(str(d) for d in v.info["dims"])
        spacing = ", ".join("{:g}".format(x) for x in v.info["spacing"])
        L.append(f"**{sc['title']}**: {dims} samples, spacing {spacing}, box {vec(sc['box'][0], '{:g}')}–"
                 f"{vec(sc['box'][1], '{:g}')}; azimuth {cam['azimuth']:g}, elevation {cam['elevation']:g}, "
                 f"distance {cam['distance']:g} bounding radii, fov {cam['fov']:g}° → VTK camera position "
                 f"{vec(v.camera['position'])}, focal point {vec(v.camera['focal_point'])}, view up "
                 f"{vec(v.camera['view_up'], '{:g}')}, view angle {cam['fov']:g}; step {sc['step']:g} voxel = "
                 f"VTK sample distance {v.sample_distance:g}, opacity unit distance {v.unit:g}; early "
                 f"termination {ert}; shading ambient {sh['ambient']:g}, diffuse {sh['diffuse']:g}, specular "
                 f"{sh['specular']:g}, power {sh['shininess']:g}; transfer function `{json.dumps(sc['tf'])}`.")
        L.append("")
    ex = next((c for c in configs if c["renderer"] == "bccray" and c["shaded"]), None)
    if ex:
        L.append("A bccray command as run (temporary paths):")
        L.append("")
        L.append("```sh")
        L.append(" ".join(ex["command"]))
        L.append("```")
        L.append("")
    if kept:
        L.append("## Images")
        L.append("")
        L.append(f"Scaled down to at most {THUMBNAIL} pixels a side (the RMSE above uses the full frames).")
        L.append("")
        cols = [("-vtk-fixedpoint", "VTK FixedPoint")]
        if any("-vtk-gpu" in k for k in kept):
            cols.append(("-vtk-gpu", "VTK GPU ray cast"))
        cols.append(("-bccray-", f"bccray {schemes[0][0].upper()} {schemes[0][1]}"))
        L.append("| scene | " + " | ".join(t for _, t in cols) + " |")
        L.append("|---|" + "---|" * len(cols))
        for sc in scenes:
            for shaded in ("unshaded", "shaded"):
                names = sorted(k for k in kept if k.startswith(f"{sc['name']}-{shaded}-"))
                cells = [next((f"![]({n})" for n in names if m in n), "—") for m, _ in cols]
                L.append(f"| {sc['title']}, {shaded} | " + " | ".join(cells) + " |")
        L.append("")
    with open(os.path.join(args.out, "peer.md"), "w") as fh:
        fh.write("\n".join(L))
    print("\n".join(L))
