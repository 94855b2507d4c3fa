"""3D pictures of a solver run with ParaView: the FE part's surface coloured by its largest
principal strain, the DEs as spheres of their own diameter, the broken beams in red.

usage: pvbatch scripts/render.py RUN_DIR [--times T ...] [--animation] [--out PREFIX]
                                 [--size W H] [--state FILE]
  RUN_DIR      a solver output directory (results_fe.xdmf, results_de.xdmf,
               results_beams.xdmf)
  --times T    simulation times to draw (s; each the frame at or before it); default: the
               last frame
  --animation  also every frame, as PREFIX_anim.NNNN.png
  --out PREFIX picture names PREFIX_t<time>.png (default: RUN_DIR/picture)
  --size W H   pixels (default 1600 1000)
  --state FILE also write a ParaView state (a Python script) that builds the same pipeline
               on this run: File > Load State in ParaView opens it
On a machine without a display run it under xvfb-run: xvfb-run -a pvbatch scripts/render.py
... (scripts/install-deps.sh --paraview installs both).
"""
import argparse
import inspect
import os
import sys


def build_pipeline(run_dir):
    """Readers and views for RUN_DIR: returns (view, sources) with sources['fe'|'de'|'beams']."""
    from paraview import simple

    def part(name):
        return simple.OpenDataFile(os.path.join(run_dir, f"results_{name}.xdmf"))

    fe, de, beams = part("fe"), part("de"), part("beams")
    view = simple.GetActiveViewOrCreate("RenderView")
    view.Background = [1.0, 1.0, 1.0]
    view.OrientationAxesVisibility = 1
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass

    surface = simple.ExtractSurface(Input=fe)
    shown = simple.Show(surface, view)
    simple.ColorBy(shown, ("CELLS", "max_principal_strain"))
    lut = simple.GetColorTransferFunction("max_principal_strain")
    lut.ApplyPreset("Cool to Warm", True)
    shown.SetScalarBarVisibility(view, True)
    bar = simple.GetScalarBar(lut, view)
    bar.Title = "FE max principal strain"
    bar.ComponentTitle = ""
    bar.TitleColor = bar.LabelColor = [0.1, 0.1, 0.1]
    shown.Opacity = 0.6

    spheres = simple.Glyph(Input=de, GlyphType="Sphere")
    spheres.ScaleArray = ["POINTS", "diameter"]
    spheres.ScaleFactor = 1.0  # the sphere source has radius 0.5: diameter 1 at scale 1
    spheres.OrientationArray = ["POINTS", "No orientation array"]
    spheres.GlyphMode = "All Points"
    spheres.GlyphType.ThetaResolution = 12
    spheres.GlyphType.PhiResolution = 8
    de_shown = simple.Show(spheres, view)
    de_shown.ColorArrayName = ["POINTS", ""]
    de_shown.AmbientColor = de_shown.DiffuseColor = [0.75, 0.75, 0.78]

    broken = simple.Threshold(Input=beams, Scalars=["CELLS", "broken"])
    try:
        broken.LowerThreshold, broken.UpperThreshold = 0.5, 1.5
    except AttributeError:  # ParaView before 5.10
        broken.ThresholdRange = [0.5, 1.5]
    broken_shown = simple.Show(broken, view)
    broken_shown.ColorArrayName = ["CELLS", ""]
    broken_shown.AmbientColor = broken_shown.DiffuseColor = [0.85, 0.1, 0.1]
    broken_shown.LineWidth = 3.0
    broken_shown.RenderLinesAsTubes = 1

    view.CameraPosition = [1.0, -1.6, 1.3]
    view.CameraFocalPoint = [0.0, 0.0, 0.0]
    view.CameraViewUp = [0.0, 0.0, 1.0]
    simple.ResetCamera(view)
    view.GetActiveCamera().Dolly(1.15)
    return view, {"fe": fe, "de": de, "beams": beams, "fe_shown": shown}


def show_time(view, sources, t):
    """Moves the view to time t, the strain colours scaled to that frame's range."""
    from paraview import simple

    scene = simple.GetAnimationScene()
    scene.AnimationTime = t
    view.ViewTime = t
    sources["fe_shown"].RescaleTransferFunctionToDataRange(False, True)
    simple.Render(view)


STATE_TEMPLATE = '''# ParaView state for the solver run in {run_dir}, written by scripts/render.py:
# File > Load State in ParaView (or pvpython this_file.py). It opens the run's
# results_fe.xdmf, results_de.xdmf and results_beams.xdmf and shows the FE surface by its
# largest principal strain, the DEs as spheres and the broken beams in red.
import os
{source}
view, sources = build_pipeline({run_dir!r})
from paraview import simple
simple.GetAnimationScene().UpdateAnimationUsingDataTimeSteps()
show_time(view, sources, sources["fe"].TimestepValues[-1])
'''


def write_state(path, run_dir):
    with open(path, "w") as f:
        f.write(STATE_TEMPLATE.format(run_dir=os.path.abspath(run_dir),
                                      source=inspect.getsource(build_pipeline) + "\n\n" +
                                      inspect.getsource(show_time)))


def frame_time(times, t):
    """The frame at or before t (the first one if t precedes them all)."""
    earlier = [x for x in times if x <= t * (1 + 1e-12)]
    return earlier[-1] if earlier else times[0]


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("--times", type=float, nargs="+")
    ap.add_argument("--animation", action="store_true")
    ap.add_argument("--out")
    ap.add_argument("--size", type=int, nargs=2, default=[1600, 1000])
    ap.add_argument("--state")
    args = ap.parse_args(argv[1:])
    for name in ("fe", "de", "beams"):
        path = os.path.join(args.run_dir, f"results_{name}.xdmf")
        if not os.path.isfile(path):
            print(f"render: {path} is missing (a solver output directory holds "
                  "results_fe.xdmf, results_de.xdmf and results_beams.xdmf)", file=sys.stderr)
            return 2
    from paraview import simple

    view, sources = build_pipeline(args.run_dir)
    view.ViewSize = args.size
    times = list(sources["fe"].TimestepValues) or [0.0]
    prefix = args.out or os.path.join(args.run_dir, "picture")
    scene = simple.GetAnimationScene()
    scene.UpdateAnimationUsingDataTimeSteps()
    for t in args.times or [times[-1]]:
        at = frame_time(times, t)
        show_time(view, sources, at)
        name = f"{prefix}_t{at:.6g}.png"
        simple.SaveScreenshot(name, view, ImageResolution=args.size)
        print(f"render: {name} (frame at t = {at:.6g} s)")
    if args.animation:
        # The strain colours of the last frame for the whole sequence, so they mean the same.
        show_time(view, sources, times[-1])
        for k, at in enumerate(times):
            scene.AnimationTime = at
            view.ViewTime = at
            simple.SaveScreenshot(f"{prefix}_anim.{k:04d}.png", view, ImageResolution=args.size)
        print(f"render: {prefix}_anim.NNNN.png ({len(times)} frames)")
    if args.state:
        write_state(args.state, args.run_dir)
        print(f"render: {args.state} (File > Load State in ParaView)")
    return 0


if __name__ == "__main__":
    code = main(sys.argv)
    # Debian's pvbatch under Xvfb fails in its own teardown (X error GLXBadContext, exit 1)
    # after everything is written; the pictures are on disk, so the process ends here.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
