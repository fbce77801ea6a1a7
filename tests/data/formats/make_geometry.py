#!/usr/bin/python3
"""Writes the fixtures of per-step geometry and of the series rules of directories (issue 27)
with netCDF4, as other programs write them, and copies of VTK-written files
(tests/app/test_geometry.cpp, tests/app/test_bad_readers.cpp). Development time only; the tests
read the committed files.
  geometry/spacing/step_{0,1}.nc  the same values; step 1's coordinates have twice the spacing
  geometry/moved/step_{0,1}.nc    the same values; step 1's origin is 4 further along y
  geometry/origin.nc              one step at origin (10, -3, 2), spacing (0.5, 1, 2)
  pvd_dir/                        pvd/flow.pvd and its three .vti files (ParaView's layout)
  bad/fmt_two_formats/            a .vti and a .raw of the same size (two formats in one directory)
  bad/fmt_two_collections/        two .pvd files in one directory
  bad/fmt_spacing_huge.nc         x coordinates i * 1e200: a spacing float coordinates cannot hold"""
import os
import shutil

import netCDF4
import numpy as np

from make_fixtures import NX, NY, NZ, field

HERE = os.path.dirname(os.path.abspath(__file__))
BAD = os.path.join(HERE, "..", "bad")


def fresh(path):
    shutil.rmtree(path, ignore_errors=True)
    os.makedirs(path)
    return path


def netcdf_step(path, time, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0)):
    """A 3-D float 'density' (z, y, x) of the float field's step 0 with CF coordinates x, y, z."""
    with netCDF4.Dataset(path, "w", format="NETCDF4_CLASSIC") as nc:
        nc.createDimension("z", NZ)
        nc.createDimension("y", NY)
        nc.createDimension("x", NX)
        if time is not None:
            t = nc.createVariable("time", "f8", ())
            t.units = "seconds since 2020-01-01"
            t.assignValue(time)
        for axis, n, step, o in (("x", NX, spacing[0], origin[0]), ("y", NY, spacing[1], origin[1]),
                                 ("z", NZ, spacing[2], origin[2])):
            c = nc.createVariable(axis, "f8", (axis,))
            c.units = "m"
            c[:] = o + step * np.arange(n)
        v = nc.createVariable("density", "f4", ("z", "y", "x"))
        v.units = "kg m-3"
        v[:] = field(0)


d = fresh(os.path.join(HERE, "geometry/spacing"))
netcdf_step(os.path.join(d, "step_0.nc"), 0.0)
netcdf_step(os.path.join(d, "step_1.nc"), 1.0, spacing=(2.0, 2.0, 2.0))
d = fresh(os.path.join(HERE, "geometry/moved"))
netcdf_step(os.path.join(d, "step_0.nc"), 0.0)
netcdf_step(os.path.join(d, "step_1.nc"), 1.0, origin=(0.0, 4.0, 0.0))
netcdf_step(os.path.join(HERE, "geometry/origin.nc"), None, spacing=(0.5, 1.0, 2.0), origin=(10.0, -3.0, 2.0))

d = fresh(os.path.join(HERE, "pvd_dir"))
for f in ("flow.pvd", "flow_0.vti", "flow_1.vti", "flow_2.vti"):
    shutil.copy(os.path.join(HERE, "pvd", f), d)

d = fresh(os.path.join(BAD, "fmt_two_formats"))
shutil.copy(os.path.join(HERE, "vti/ascii.vti"), os.path.join(d, "a_0.vti"))
field(1).astype("<f4").tofile(os.path.join(d, f"a_1_{NX}x{NY}x{NZ}_float32.raw"))
d = fresh(os.path.join(BAD, "fmt_two_collections"))
shutil.copy(os.path.join(HERE, "vti/ascii.vti"), os.path.join(d, "step.vti"))
for name in ("a.pvd", "b.pvd"):
    with open(os.path.join(d, name), "w") as f:
        f.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
                '    <DataSet timestep="0" group="" part="0" file="step.vti"/>\n  </Collection>\n</VTKFile>\n')
netcdf_step(os.path.join(BAD, "fmt_spacing_huge.nc"), None, spacing=(1e200, 1.0, 1.0))
