#!/usr/bin/python3
"""The reference job for tvvr's speed target: VTK's CPU ray caster on the same series.

Renders every step of a NRRD series with vtkFixedPointVolumeRayCastMapper at 256x256,
shading on, 1-voxel sample distance, offscreen, one new volume per frame (as a time series
needs), and prints one CSV line: steps,seconds_total,seconds_per_step. Run it as a process
and time the process too (`/usr/bin/time`): the target compares whole jobs, start-up included.

    xvfb-run -a /usr/bin/python3 bench/vtk_reference.py demo-data
    xvfb-run -a /usr/bin/python3 bench/vtk_reference.py demo-data --tf bench/opaque_shaded_tf.json

--image N renders N x N frames instead (tvvr render --image NxN).

--camera AZ,EL,DIST,FOV places the camera as tvvr render --azimuth AZ --elevation EL --distance
DIST --fov FOV does (eye = centre + DIST x the grid's diagonal x (cos EL cos AZ, cos EL sin AZ,
sin EL), view up +z, FOV the vertical view angle) instead of ResetCamera, Azimuth(35),
Elevation(25). --material A,D,S,P sets the volume's ambient, diffuse and specular coefficients
and specular power (VTK's defaults otherwise). The scene speed against VTK is judged on
(/work/shared/bench/README.md): --tf peer-tf.json --camera -38.66,25.1,1.8,30 --material
0.25,0.7,0.3,16.

--data-range LO,HI rescales the --tf map from its own span [x_first, x_last] (of its colour
points) to [LO, HI], opacity points too, as ParaView's "rescale to data range" and tvvr render's
default placement (--tf-range data) do; without it the file's x are data values.

--png FILE writes the last frame there (after the timing), to check that the scenes match.

--tf FILE uses a ParaView colour-map JSON (RGBPoints, Points; x in data values) instead of the
default: tvvr render --tf FILE reads the same file (bench/opaque_shaded_tf.json is the opaque,
shaded reference scene, most of the volume visible).

Needs Debian's python3-vtk9, python3-numpy and xvfb (VTK 9.1 there renders through X, so
offscreen rendering still needs a display). Not part of the build or the tests.
"""
import glob
import json
import os
import sys
import time

import numpy as np
import vtk
from vtk.util import numpy_support


def read_nrrd(path):
    """An attached, raw, little-endian NRRD as tvvr synth writes it (Debian's vtkNrrdReader
    is the MPI one and refuses to run without an MPI controller)."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"\n\n") + 2
    fields = {}
    for line in data[:end].decode().splitlines()[1:]:
        if ":" in line and not line.startswith("#"):
            k, v = line.split(":", 1)
            fields[k.strip()] = v.strip()
    if fields.get("encoding") != "raw":
        sys.exit(f"{path}: only raw NRRD here")
    dims = [int(x) for x in fields["sizes"].split()]
    dtype = {"float": "<f4", "uint8": "u1", "uint16": "<u2", "unsigned char": "u1"}[fields["type"]]
    arr = np.frombuffer(data, dtype=dtype, offset=end)
    img = vtk.vtkImageData()
    img.SetDimensions(*dims)
    img.GetPointData().SetScalars(numpy_support.numpy_to_vtk(arr, deep=True))
    return img


def load_tf(path, ctf, otf, data_range=None):
    with open(path) as f:
        cm = json.load(f)
    if isinstance(cm, list):
        cm = cm[0]
    rgb = cm["RGBPoints"]
    x = lambda v: v
    if data_range:
        a, b = rgb[0], rgb[-4]
        x = lambda v: data_range[0] + (v - a) * (data_range[1] - data_range[0]) / (b - a)
    for i in range(0, len(rgb), 4):
        ctf.AddRGBPoint(x(rgb[i]), *rgb[i + 1:i + 4])
    pts = cm.get("Points", [])
    for i in range(0, len(pts), 4):
        otf.AddPoint(x(pts[i]), pts[i + 1], pts[i + 2], pts[i + 3])


def main():
    args = sys.argv[1:]
    tf_file = None
    if "--tf" in args:
        i = args.index("--tf")
        tf_file = args[i + 1]
        del args[i:i + 2]
    camera = material = None
    for name in ("--camera", "--material"):
        if name in args:
            i = args.index(name)
            vals = [float(x) for x in args[i + 1].split(",")]
            if len(vals) != 4:
                sys.exit(f"{name}: expected four numbers separated by commas, got {args[i + 1]}")
            camera, material = (vals, material) if name == "--camera" else (camera, vals)
            del args[i:i + 2]
    data_range = None
    if "--data-range" in args:
        i = args.index("--data-range")
        data_range = [float(v) for v in args[i + 1].split(",")]
        del args[i:i + 2]
    png = None
    if "--png" in args:
        i = args.index("--png")
        png = args[i + 1]
        del args[i:i + 2]
    image = 256
    if "--image" in args:  # --image N: N x N frames (tvvr render --image NxN)
        i = args.index("--image")
        image = int(args[i + 1])
        del args[i:i + 2]
    d = args[0]
    files = sorted(glob.glob(os.path.join(d, "*.nrrd")))
    if not files:
        sys.exit(f"{d}: no .nrrd files")
    t0 = time.perf_counter()
    ren = vtk.vtkRenderer()
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    win.SetSize(image, image)
    ctf = vtk.vtkColorTransferFunction()
    otf = vtk.vtkPiecewiseFunction()
    if tf_file:
        load_tf(tf_file, ctf, otf, data_range)
    # tvvr's "vorticity" preset over [0, 1] (the synth series' range is about that).
    for x, r, g, b in [] if tf_file else [(0.0, .05, .05, .25), (0.2, .1, .35, .75), (0.4, .2, .75, .85),
                       (0.6, .95, .85, .3), (0.8, .95, .4, .1), (1.0, 1, .95, .9)]:
        ctf.AddRGBPoint(x, r, g, b)
    for x, a in [] if tf_file else [(0.0, 0), (0.12, 0), (0.3, .04), (0.6, .25), (1.0, .6)]:
        otf.AddPoint(x, a)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOn()
    if material:
        prop.SetAmbient(material[0])
        prop.SetDiffuse(material[1])
        prop.SetSpecular(material[2])
        prop.SetSpecularPower(material[3])
    vol = vtk.vtkVolume()
    vol.SetProperty(prop)
    ren.AddVolume(vol)
    for i, f in enumerate(files):
        mapper = vtk.vtkFixedPointVolumeRayCastMapper()
        mapper.SetInputData(read_nrrd(f))
        mapper.SetSampleDistance(1.0)
        mapper.SetAutoAdjustSampleDistances(0)
        vol.SetMapper(mapper)
        if i == 0 and camera:
            import math
            dims = mapper.GetInput().GetDimensions()
            ext = [d - 1.0 for d in dims]
            centre = [e / 2 for e in ext]
            diag = math.sqrt(sum(e * e for e in ext)) or 1.0
            az, el = math.radians(camera[0]), math.radians(camera[1])
            towards = [math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]
            cam = ren.GetActiveCamera()
            cam.SetFocalPoint(*centre)
            cam.SetPosition(*[c + camera[2] * diag * t for c, t in zip(centre, towards)])
            cam.SetViewUp(0, 0, 1)
            cam.SetViewAngle(camera[3])
            ren.ResetCameraClippingRange()
        elif i == 0:
            ren.ResetCamera()
            cam = ren.GetActiveCamera()
            cam.Azimuth(35)
            cam.Elevation(25)
        win.Render()
    t = time.perf_counter() - t0
    print(f"{len(files)},{t:.4f},{t / len(files):.4f}")
    if png:
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(win)
        grab.Update()
        w = vtk.vtkPNGWriter()
        w.SetFileName(png)
        w.SetInputConnection(grab.GetOutputPort())
        w.Write()


if __name__ == "__main__":
    main()
