#!/usr/bin/env python3
"""Peer comparison: bccray against VTK's CPU volume ray caster on the same scenes, timed in one run.

    xvfb-run -a tools/peer_vtk.py [--rounds 3] [--repeat 5] [--out docs/bench/peer]
        [--bccray build/bccray] [--note 'a clean build of COMMIT'] [--scenes ml,colin27]
        [--schemes cc:trilinear,bcc:sheared,bcc:barycentric] [--size 512x512] [--quick]
        [--no-lattice] [--no-gpu | --force-gpu]

Needs Debian's python3-vtk9 (VTK 9.1; it lives in /usr/bin/python3, which the script re-executes
itself under when the python3 on PATH has no VTK) and an X server: without $DISPLAY it re-executes
itself under `xvfb-run -a` (packages xvfb and xauth; tools/install-deps.sh installs all three).

Scenes (both renderers read the same samples and use the same view, step, transfer function and
shading; docs/benchmarks.md#peer-comparison says what is matched and what is not):
  ml       Marschner-Lobb sampled on a 65^3 CC grid over [-1,1]^3 at the points bccray's
           `--synth ml --res 64 --grid cc` uses, quantised to uint8 as round(255 f), written once to
           a raw file that both read (spacing 1); a low-opacity transfer function with nothing
           transparent (no early termination, no empty space), azimuth 30, elevation 20,
           distance 3, fov 30.
  colin27  /usr/share/mricron/templates/ch2.nii.gz with examples/colin27-cc.json's transfer
           function, shading and camera; early termination at 0.99; bccray's jitter off.
Each scene is rendered 512x512 at step 0.5 voxel, unshaded and shaded (Blinn-Phong headlight), by
VTK's vtkFixedPointVolumeRayCastMapper (linear interpolation, all cores) and by bccray on its
default Vulkan device with CC trilinear and, on the CC volume resampled to BCC on loading, BCC
sheared and barycentric; shaded, each scheme also with `--gradients lattice` (a gradient per sample,
computed on loading, as VTK computes one per voxel; --no-lattice leaves these out).
vtkGPUVolumeRayCastMapper (what vtkSmartVolumeMapper's GPU mode uses) is
timed too when OpenGL runs on a real GPU; under llvmpipe or another Mesa software renderer it is
skipped with a note.

Timing: every round renders every configuration once, alternating which renderer goes first. VTK:
after a warm-up Render(), the wall time of --repeat Render() calls with the camera fixed (the mapper
recasts every ray each time: its own cast time, GetTimeToDraw(), is recorded beside it). bccray:
`render --repeat N --stats`, whose render_ms is the median of N GPU-timestamped dispatches after a
warm-up; the command's wall time (start, load, pipeline, upload, warm-up and N renders) is recorded
for context. Per configuration the table gives the median over rounds of the per-round medians, the
min-max over all renders, and the median over rounds of the per-round ratio to VTK FixedPoint on
the same scene and shading (paired, so that the drift of a shared machine cancels).

Writes peer.md (Markdown table and notes), peer.json (everything, per round) and one PNG per
renderer and scene variant (VTK FixedPoint, VTK GPU where timed, bccray CC trilinear) to --out.
"""
import argparse
import json
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

from peer_report import THUMBNAIL, image_difference, save_thumbnail, write_png, write_report

REEXEC_MARK = "BCCRAY_PEER_VTK_REEXEC"
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
COLIN27 = "/usr/share/mricron/templates/ch2.nii.gz"
SCHEMES = [("cc", "trilinear"), ("bcc", "sheared"), ("bcc", "barycentric")]

# ML's transfer function, data units of the uint8 volume (0..255): [value, r, g, b, a], `a` the
# opacity of a slab one voxel thick (bccray's convention; VTK's ScalarOpacityUnitDistance = 1
# voxel is the same). Nothing is transparent, and the largest opacity, 0.03 per voxel, keeps the
# longest ray (the cube's diagonal, 111 voxels) below 1 - 0.97^111 = 0.966 accumulated opacity:
# neither renderer terminates a ray early, neither leaps over empty space.
ML_TF = [
    [0, 0.10, 0.15, 0.60, 0.004],
    [80, 0.15, 0.45, 0.95, 0.010],
    [128, 1.00, 0.85, 0.30, 0.030],
    [176, 0.95, 0.35, 0.20, 0.012],
    [255, 0.90, 0.90, 0.90, 0.020],
]
# bccray's default shading coefficients (docs/cli.md), used for ML.
ML_SHADING = {"ambient": 0.25, "diffuse": 0.65, "specular": 0.3, "shininess": 24}


def die(msg, code=2):
    print("peer_vtk: " + msg, file=sys.stderr)
    sys.exit(code)


def ensure_environment():
    """VTK importable and an X display, re-executing under /usr/bin/python3 or xvfb-run if needed."""
    try:
        import vtkmodules  # noqa: F401
    except ImportError:
        sysPy = "/usr/bin/python3"
        if (os.path.exists(sysPy) and os.path.realpath(sys.executable) != os.path.realpath(sysPy)
                and not os.environ.get(REEXEC_MARK + "_PY")):
            env = dict(os.environ, **{REEXEC_MARK + "_PY": "1"})
            os.execve(sysPy, [sysPy, os.path.abspath(__file__)] + sys.argv[1:], env)
        die("VTK for Python is missing (apt-get install python3-vtk9, or tools/install-deps.sh)")
    if not os.environ.get("DISPLAY"):
        if os.environ.get(REEXEC_MARK + "_X"):
            die("no X display even under xvfb-run")
        xvfb = shutil.which("xvfb-run")
        if not xvfb or not shutil.which("xauth") or not shutil.which("Xvfb"):
            die("no $DISPLAY and no xvfb-run/Xvfb/xauth to make one (apt-get install xvfb xauth)")
        env = dict(os.environ, **{REEXEC_MARK + "_X": "1"})
        os.execve(xvfb, [xvfb, "-a", "-s", "-screen 0 1280x1024x24", sys.executable,
                         os.path.abspath(__file__)] + sys.argv[1:], env)


# --------------------------------------------------------------------------------------------
# Scenes


def marschner_lobb(x, y, z):
    # engine/volume.cpp marschnerLobb(): alpha = 0.25, f_M = 6.
    alpha, fM, pi = 0.25, 6.0, math.pi
    r = math.sqrt(x * x + y * y)
    rho = math.cos(2.0 * pi * fM * math.cos(pi * r / 2.0))
    return (1.0 - math.sin(pi * z / 2.0) + alpha * (1.0 + rho)) / (2.0 * (1.0 + alpha))


def write_ml_raw(path, n=64):
    """ML at the CC points -1 + i*2/n, i = 0..n (bccray's --synth ml --res n --grid cc without its
    padding), x fastest; f in [0,1] -> round(255 f)."""
    t = 2.0 / n
    coords = [-1.0 + i * t for i in range(n + 1)]
    out = bytearray()
    for z in coords:
        for y in coords:
            for x in coords:
                f = marschner_lobb(x, y, z)
                out.append(min(255, max(0, int(math.floor(255.0 * f + 0.5)))))
    with open(path, "wb") as fh:
        fh.write(out)
    return n + 1


def orbit_camera(box_min, box_max, azimuth, elevation, distance):
    """engine/render_setup.cpp orbitCamera(): eye = centre + dir * distance * bounding radius."""
    az, el = math.radians(azimuth), math.radians(elevation)
    d = (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))
    centre = [0.5 * (a + b) for a, b in zip(box_min, box_max)]
    radius = 0.5 * math.sqrt(sum((b - a) ** 2 for a, b in zip(box_min, box_max)))
    eye = [c + di * distance * radius for c, di in zip(centre, d)]
    up = [-math.sin(az), math.cos(az), 0.0] if abs(math.cos(el)) < 1e-9 else [0.0, 0.0, 1.0]
    return eye, centre, up


def make_scenes(names, work, size):
    scenes = []
    for name in names:
        if name == "ml":
            raw = os.path.join(work, "ml64.raw")
            n = write_ml_raw(raw)
            tf = os.path.join(work, "ml-tf.json")
            with open(tf, "w") as fh:
                json.dump(ML_TF, fh)
            scenes.append({
                "name": "ml", "title": "ML 65³ uint8",
                "vtk_source": ("raw", raw, n),
                "bccray_volume": ["--volume", raw, "--raw-dims", f"{n},{n},{n}", "--raw-type", "uint8",
                                  "--raw-spacing", "1,1,1"],
                "box": ([0.0] * 3, [float(n - 1)] * 3), "spacing": 1.0,
                "tf": ML_TF, "tf_file": tf, "shading": dict(ML_SHADING),
                "camera": {"azimuth": 30.0, "elevation": 20.0, "distance": 3.0, "fov": 30.0},
                "step": 0.5, "ert": 1.0, "background": [0.0, 0.0, 0.0], "size": size,
            })
        elif name == "colin27":
            if not os.path.exists(COLIN27):
                print(f"peer_vtk: {COLIN27} is missing (apt-get install mricron-data): colin27 skipped",
                      file=sys.stderr)
                continue
            with open(os.path.join(ROOT, "examples", "colin27-cc.json")) as fh:
                sc = json.load(fh)
            tf = os.path.join(work, "colin27-tf.json")
            with open(tf, "w") as fh:
                json.dump(sc["transfer_function"], fh)
            sh = sc["shading"]
            scenes.append({
                "name": "colin27", "title": "Colin27 181×217×181 uint8",
                "vtk_source": ("nifti", COLIN27, None),
                "bccray_volume": ["--volume", COLIN27],
                "box": None, "spacing": None,  # from the file (VTK reader), checked against bccray
                "tf": sc["transfer_function"], "tf_file": tf,
                "shading": {k: sh[k] for k in ("ambient", "diffuse", "specular", "shininess")},
                "camera": dict(sc["camera"]), "step": float(sc["step"]), "ert": float(sc["ert"]),
                "background": list(sc["background"]), "size": size,
            })
        else:
            die(f"unknown scene '{name}' (ml, colin27)")
    return scenes


# --------------------------------------------------------------------------------------------
# VTK


class VtkScene:
    def __init__(self, scene, mapper_kind):
        from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
        from vtkmodules.vtkIOImage import vtkImageReader2, vtkNIFTIImageReader
        from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkLight, vtkRenderer,
                                                 vtkRenderWindow, vtkVolume, vtkVolumeProperty)
        import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (the OpenGL render window)
        import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401  (the GPU mapper's factory)
        from vtkmodules.vtkRenderingVolume import vtkFixedPointVolumeRayCastMapper
        kind, path, n = scene["vtk_source"]
        if kind == "raw":
            reader = vtkImageReader2()
            reader.SetFileName(path)
            reader.SetFileDimensionality(3)
            reader.SetDataScalarTypeToUnsignedChar()
            reader.SetNumberOfScalarComponents(1)
            reader.SetDataExtent(0, n - 1, 0, n - 1, 0, n - 1)
            reader.SetDataSpacing(1.0, 1.0, 1.0)
            reader.SetDataOrigin(0.0, 0.0, 0.0)
            reader.FileLowerLeftOn()  # x fastest, then y, then z, as in the file: no row flip
        else:
            reader = vtkNIFTIImageReader()
            reader.SetFileName(path)
        reader.Update()
        self.reader = reader
        image = reader.GetOutput()
        self.dims = image.GetDimensions()
        self.spacing = image.GetSpacing()
        b = image.GetBounds()
        box = ([b[0], b[2], b[4]], [b[1], b[3], b[5]])
        if scene["box"] is None:
            scene["box"], scene["spacing"] = box, min(self.spacing)
        self.info = {"dims": list(self.dims), "spacing": list(self.spacing), "bounds": list(b),
                     "scalar_type": image.GetScalarTypeAsString(),
                     "scalar_range": list(image.GetScalarRange())}
        if kind == "nifti":
            self.info["qfac"] = reader.GetQFac()
            if reader.GetQFac() < 0:
                die(f"{path}: qfac = -1: VTK reverses the slices, bccray does not; not comparable")
        unit = scene["spacing"]  # bccray's opacity unit: one (equivalent CC) voxel
        sample_distance = scene["step"] * unit

        ctf, otf = vtkColorTransferFunction(), vtkPiecewiseFunction()
        last = None
        for v, r, g, bl, a in scene["tf"]:
            x = float(v)
            if last is not None and x <= last:  # bccray: equal values make a step; VTK would replace
                x = last + 1e-6 * max(1.0, abs(last))
            ctf.AddRGBPoint(x, r, g, bl)
            otf.AddPoint(x, a)
            last = x
        ctf.ClampingOn()
        otf.ClampingOn()
        prop = vtkVolumeProperty()
        prop.SetColor(ctf)
        prop.SetScalarOpacity(otf)
        prop.SetScalarOpacityUnitDistance(unit)
        prop.SetInterpolationTypeToLinear()
        prop.IndependentComponentsOn()
        sh = scene["shading"]
        prop.SetAmbient(sh["ambient"])
        prop.SetDiffuse(sh["diffuse"])
        prop.SetSpecular(sh["specular"])
        prop.SetSpecularPower(sh["shininess"])
        prop.ShadeOff()
        self.prop = prop

        if mapper_kind == "fixedpoint":
            mapper = vtkFixedPointVolumeRayCastMapper()
            mapper.SetImageSampleDistance(1.0)
            mapper.SetInteractiveSampleDistance(sample_distance)
            mapper.IntermixIntersectingGeometryOff()
        else:
            from vtkmodules.vtkRenderingVolume import vtkGPUVolumeRayCastMapper
            mapper = vtkGPUVolumeRayCastMapper()
            mapper.SetUseJittering(0)
        mapper.SetInputConnection(reader.GetOutputPort())
        mapper.SetBlendModeToComposite()
        mapper.AutoAdjustSampleDistancesOff()
        mapper.LockSampleDistanceToInputSpacingOff()
        mapper.SetSampleDistance(sample_distance)
        self.mapper = mapper
        self.mapper_kind = mapper_kind

        volume = vtkVolume()
        volume.SetMapper(mapper)
        volume.SetProperty(prop)
        ren = vtkRenderer()
        ren.SetBackground(*scene["background"])
        ren.AutomaticLightCreationOff()
        ren.TwoSidedLightingOn()
        light = vtkLight()  # bccray's headlight: white, intensity 1, ambient included
        light.SetLightTypeToHeadlight()
        light.SetAmbientColor(1.0, 1.0, 1.0)
        light.SetDiffuseColor(1.0, 1.0, 1.0)
        light.SetSpecularColor(1.0, 1.0, 1.0)
        light.SetIntensity(1.0)
        ren.AddLight(light)
        ren.AddVolume(volume)
        cam = scene["camera"]
        eye, centre, up = orbit_camera(scene["box"][0], scene["box"][1], cam["azimuth"],
                                       cam["elevation"], cam["distance"])
        c = ren.GetActiveCamera()
        c.ParallelProjectionOff()
        c.SetPosition(*eye)
        c.SetFocalPoint(*centre)
        c.SetViewUp(*up)
        c.SetViewAngle(cam["fov"])  # vertical, as bccray's fov
        ren.ResetCameraClippingRange()
        win = vtkRenderWindow()
        win.SetOffScreenRendering(1)
        win.SetMultiSamples(0)
        win.SetSize(*scene["size"])
        win.AddRenderer(ren)
        self.camera = {"position": eye, "focal_point": centre, "view_up": up, "view_angle": cam["fov"]}
        self.sample_distance = sample_distance
        self.unit = unit
        self.ren, self.win, self.volume = ren, win, volume

    def set_shading(self, shaded):
        if shaded:
            self.prop.ShadeOn()
        else:
            self.prop.ShadeOff()

    def render_once(self):
        t0 = time.perf_counter()
        self.win.Render()
        if self.mapper_kind == "gpu" and hasattr(self.win, "WaitForCompletion"):
            self.win.WaitForCompletion()  # the GPU's work, not only its submission
        return time.perf_counter() - t0

    def time_renders(self, repeat):
        self.render_once()  # warm-up: gradients, tables, shading tables for this shading
        walls, casts = [], []
        for _ in range(repeat):
            walls.append(self.render_once())
            casts.append(self.mapper.GetTimeToDraw())
        return walls, casts

    def save_png(self, path):
        from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter
        self.win.Render()
        grab = vtkWindowToImageFilter()
        grab.SetInput(self.win)
        grab.SetInputBufferTypeToRGB()
        grab.ReadFrontBufferOff()
        grab.Update()
        write_png(grab.GetOutputPort(), path)


def gl_renderer(win):
    caps = win.ReportCapabilities() or ""
    for line in caps.splitlines():
        if "renderer string" in line.lower():
            return line.split(":", 1)[1].strip()
    return "unknown"


def is_software_gl(renderer):
    r = renderer.lower()
    return any(s in r for s in ("llvmpipe", "softpipe", "swrast", "software", "lavapipe", "unknown"))


# --------------------------------------------------------------------------------------------
# bccray


def bccray_command(exe, scene, grid, interp, shaded, repeat, png, lattice=False):
    cam, sh = scene["camera"], scene["shading"]
    w, h = scene["size"]
    cmd = [exe, "render"] + scene["bccray_volume"] + [
        "--grid", grid, "--interp", interp, "--tf", scene["tf_file"],
        "--azimuth", repr(cam["azimuth"]), "--elevation", repr(cam["elevation"]),
        "--distance", repr(cam["distance"]), "--fov", repr(cam["fov"]),
        "--step", repr(scene["step"]), "--ert", repr(scene["ert"]), "--jitter", "off",
        "--shading", "phong" if shaded else "none",
        "--ambient", repr(sh["ambient"]), "--diffuse", repr(sh["diffuse"]),
        "--specular", repr(sh["specular"]), "--shininess", str(int(sh["shininess"])),
        "--background", ",".join(repr(float(c)) for c in scene["background"]),
        "--size", f"{w}x{h}", "--repeat", str(repeat), "--stats", "-o", png]
    if lattice:
        cmd += ["--gradients", "lattice"]
    return cmd


def run_bccray(cmd):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        die(f"bccray failed (exit {p.returncode}): {' '.join(cmd)}\n{p.stderr.strip()}", 1)
    stats = None
    for line in p.stdout.splitlines():
        line = line.strip()
        if line.startswith("{"):
            stats = json.loads(line)
    if stats is None:
        die("bccray printed no --stats line: " + " ".join(cmd), 1)
    return stats, wall


# --------------------------------------------------------------------------------------------
# Images


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds (3)")
    ap.add_argument("--repeat", type=int, default=5,
                    help="timed renders per configuration and round, after a warm-up (5)")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "bench", "peer"),
                    help="output directory (docs/bench/peer)")
    ap.add_argument("--bccray", default=os.path.join(ROOT, "build", "bccray"), help="bccray binary")
    ap.add_argument("--scenes", default="ml,colin27", help="comma list of ml, colin27 (both)")
    ap.add_argument("--no-lattice", action="store_true",
                    help="do not also time bccray's shaded renders with --gradients lattice")
    ap.add_argument("--schemes", default=",".join(f"{g}:{i}" for g, i in SCHEMES),
                    help="bccray grid:interp list (cc:trilinear,bcc:sheared,bcc:barycentric)")
    ap.add_argument("--size", default="512x512", help="image size WxH (512x512)")
    ap.add_argument("--note", default="",
                    help="provenance of the bccray binary for the report, e.g. 'a clean build of COMMIT'")
    ap.add_argument("--quick", action="store_true", help="1 round of 2 renders (a smoke test)")
    ap.add_argument("--no-gpu", action="store_true", help="never time VTK's GPU mapper")
    ap.add_argument("--force-gpu", action="store_true",
                    help="time VTK's GPU mapper even on a software OpenGL renderer (a test of the script)")
    args = ap.parse_args()
    if args.quick:
        args.rounds, args.repeat = 1, 2
    if args.rounds < 1 or args.repeat < 1:
        die("--rounds and --repeat must be positive")
    try:
        size = [int(v) for v in args.size.lower().split("x")]
        assert len(size) == 2 and min(size) > 0
    except (ValueError, AssertionError):
        die(f"bad --size '{args.size}' (WxH)")
    schemes = []
    for s in args.schemes.split(","):
        g, _, i = s.partition(":")
        if g not in ("cc", "bcc") or not i:
            die(f"bad scheme '{s}' (grid:interp, e.g. cc:trilinear)")
        schemes.append((g, i))
    exe = os.path.abspath(args.bccray)
    if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
        die(f"bccray binary not found: {exe} (build it, or give --bccray PATH)")

    ensure_environment()
    import vtkmodules
    from vtkmodules.vtkCommonCore import vtkMultiThreader, vtkVersion

    os.makedirs(args.out, exist_ok=True)
    work = tempfile.mkdtemp(prefix="peer_vtk.")
    try:
        scenes = make_scenes([s for s in args.scenes.split(",") if s], work, size)
        if not scenes:
            die("no scene to render")
        version = subprocess.run([exe, "--version"], capture_output=True, text=True).stdout.strip()
        env = {
            "vtk": vtkVersion.GetVTKVersion(), "vtk_module": os.path.dirname(vtkmodules.__file__),
            "python": sys.version.split()[0], "bccray": version, "bccray_path": exe,
            "host": platform.node(), "cpus": os.cpu_count(), "platform": platform.platform(),
            "vtk_threads_default": vtkMultiThreader.GetGlobalDefaultNumberOfThreads(),
            "date": time.strftime("%Y-%m-%d %H:%M:%S %z"),
            "rounds": args.rounds, "repeat": args.repeat,
            "bccray_mtime": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(os.path.getmtime(exe))),
            "loadavg_start": list(os.getloadavg()),
            "note": args.note,
            "checkout_head": subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                                       capture_output=True, text=True).stdout.strip(),
        }

        # Set up VTK per scene; learn the OpenGL renderer from the first window.
        for sc in scenes:
            sc["vtk"] = {"fixedpoint": VtkScene(sc, "fixedpoint")}
        first = scenes[0]["vtk"]["fixedpoint"]
        first.win.Render()
        env["gl_renderer"] = gl_renderer(first.win)
        env["vtk_threads"] = first.mapper.GetNumberOfThreads()
        gpu_note = None
        if args.no_gpu:
            gpu_note = "vtkGPUVolumeRayCastMapper not timed (--no-gpu)."
        elif is_software_gl(env["gl_renderer"]) and not args.force_gpu:
            gpu_note = (f"vtkGPUVolumeRayCastMapper (vtkSmartVolumeMapper's GPU mode) skipped: OpenGL "
                        f"renderer is '{env['gl_renderer']}', a CPU software rasteriser, not a GPU.")
        else:
            for sc in scenes:
                sc["vtk"]["gpu"] = VtkScene(sc, "gpu")
        env["gpu_note"] = gpu_note

        configs = []  # (scene, shaded, label, kind, payload)
        for sc in scenes:
            for shaded in (False, True):
                for kind in sc["vtk"]:
                    configs.append({"scene": sc, "shaded": shaded, "renderer": "vtk", "kind": kind,
                                    "label": {"fixedpoint": "VTK FixedPoint (CPU)",
                                              "gpu": "VTK GPU ray cast"}[kind]})
                for g, i in schemes:
                    configs.append({"scene": sc, "shaded": shaded, "renderer": "bccray", "grid": g,
                                    "interp": i, "label": f"bccray {g.upper()} {i}", "lattice": False})
                if shaded and not args.no_lattice:
                    for g, i in schemes:
                        configs.append({"scene": sc, "shaded": shaded, "renderer": "bccray", "grid": g,
                                        "interp": i, "label": f"bccray {g.upper()} {i}, --gradients lattice",
                                        "lattice": True})
        for c in configs:
            c["rounds"] = []

        pngs = {}
        total = args.rounds * len(configs)
        done = 0
        t_start = time.perf_counter()
        for rnd in range(args.rounds):
            for sc in scenes:
                for shaded in (False, True):
                    group = [c for c in configs if c["scene"] is sc and c["shaded"] == shaded]
                    vtk_first = rnd % 2 == 0
                    group.sort(key=lambda c: (c["renderer"] != "vtk") if vtk_first else (c["renderer"] == "vtk"))
                    for c in group:
                        tag = f"{sc['name']}-{'shaded' if shaded else 'unshaded'}"
                        if c["renderer"] == "vtk":
                            v = sc["vtk"][c["kind"]]
                            v.set_shading(shaded)
                            walls, casts = v.time_renders(args.repeat)
                            c["rounds"].append({"median_s": statistics.median(walls), "min_s": min(walls),
                                                "max_s": max(walls), "walls_s": walls, "cast_s": casts})
                            key = f"{tag}-vtk-{c['kind']}"
                            if key not in pngs:
                                png = os.path.join(work, key + ".png")
                                v.save_png(png)
                                pngs[key] = png
                        else:
                            key = f"{tag}-bccray-{c['grid']}-{c['interp']}" + ("-lattice" if c["lattice"] else "")
                            png = os.path.join(work, key + ".png")
                            cmd = bccray_command(exe, sc, c["grid"], c["interp"], shaded, args.repeat, png,
                                                 c["lattice"])
                            stats, wall = run_bccray(cmd)
                            c["command"] = cmd
                            c["rounds"].append({"median_s": stats["render_ms"] / 1000.0,
                                                "min_s": stats["render_ms_min"] / 1000.0,
                                                "max_s": stats["render_ms_max"] / 1000.0,
                                                "command_wall_s": wall, "stats": stats})
                            pngs[key] = png
                        done += 1
                        r = c["rounds"][-1]
                        print(f"[{done}/{total} {time.perf_counter() - t_start:.0f}s] round {rnd + 1} "
                              f"{tag} {c['label']}: {r['median_s']:.3f} s", file=sys.stderr, flush=True)

        env["loadavg_end"] = list(os.getloadavg())
        env["duration_s"] = time.perf_counter() - t_start
        # Paired ratios to VTK FixedPoint (same round, scene, shading), summaries, image differences.
        for c in configs:
            ref = next(r for r in configs if r["scene"] is c["scene"] and r["shaded"] == c["shaded"]
                       and r["renderer"] == "vtk" and r["kind"] == "fixedpoint")
            ratios = [a["median_s"] / b["median_s"] for a, b in zip(c["rounds"], ref["rounds"])]
            c["ratio_to_vtk_fixedpoint"] = statistics.median(ratios)
            c["ratios_per_round"] = ratios
            # The fastest renders' ratio: load from outside the run only adds time, and it slows
            # the two renderers unequally (VTK's threads more), so this is the steadier figure.
            c["fastest_ratio_to_vtk_fixedpoint"] = (min(r["min_s"] for r in c["rounds"]) /
                                                    min(r["min_s"] for r in ref["rounds"]))
            c["median_s"] = statistics.median(r["median_s"] for r in c["rounds"])
            c["min_s"] = min(r["min_s"] for r in c["rounds"])
            c["max_s"] = max(r["max_s"] for r in c["rounds"])
            if c["renderer"] == "bccray":
                c["command_wall_s"] = statistics.median(r["command_wall_s"] for r in c["rounds"])
            else:
                casts = [x for r in c["rounds"] for x in r["cast_s"]]
                c["cast_median_s"] = statistics.median(casts)
            tag = f"{c['scene']['name']}-{'shaded' if c['shaded'] else 'unshaded'}"
            vtk_png = pngs[f"{tag}-vtk-fixedpoint"]
            mine = (pngs[f"{tag}-bccray-{c['grid']}-{c['interp']}" + ("-lattice" if c["lattice"] else "")]
                    if c["renderer"] == "bccray"
                    else pngs[f"{tag}-vtk-{c['kind']}"])
            c["diff_to_vtk_fixedpoint"] = None if mine == vtk_png else image_difference(mine, vtk_png)

        # Images kept: VTK FixedPoint and bccray CC trilinear (or the first scheme), per variant.
        kept = []
        for key, png in sorted(pngs.items()):
            keep = "-vtk-" in key or key.endswith(f"-bccray-{schemes[0][0]}-{schemes[0][1]}")
            if keep:
                dst = os.path.join(args.out, key + ".png")
                save_thumbnail(png, dst, THUMBNAIL)
                kept.append(os.path.basename(dst))
        write_report(args, env, scenes, configs, kept, schemes)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
