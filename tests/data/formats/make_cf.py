#!/usr/bin/python3
"""Writes the NetCDF and HDF5 files of the CF and time rules (issues 27 and 31) with netCDF4 and
h5py, as other programs write them (not tvvr): cf/ holds valid files that must render the frames
of a plain fixture beside this script; ../bad/fmt_cf_* holds the ones refused with one line.
Development time only; the tests read the committed files.
  cf/range_inverted.nc     actual_range [5, 1]: not used, the values are scanned
  cf/range_not_finite.nc   valid_range [nan, inf]: not used, the values are scanned
  cf/range_inverted.h5     the same attributes on an HDF5 dataset
  cf/vds/vds.h5            a virtual dataset over cf/vds/source.h5 (relative to the file)
  cf/coords_float32.nc     float32 coordinates x = 1e-3 + i * 0.5e-3 (m), y, z likewise: even
                           within float precision
  cf/fill.nc, cf/fill_nan.nc  a wall of _FillValue -9999 (x = 11), and the same voxels as NaN
  cf/packed.nc             int16 codes with scale_factor 0.125 of the float field's step 0
  cf/plain.nc              the float field's step 0, as packed.nc's coordinates
  bad/fmt_cf_coords_uneven.nc: an x coordinate that is not evenly spaced (rectilinear)
  bad/fmt_cf_time_nan.nc, _time_decreasing.nc, _time_repeated.nc: 4-D with such times
  bad/fmt_cf_time_repeated.h5: 4-D HDF5 with a `time` dataset [0, 0.25, 0.25]
  bad/fmt_cf_times_files/: two 3-D NetCDF files whose times decrease in name order
  bad/fmt_cf_vds_missing.h5: a virtual dataset whose source file is not there
  bad/fmt_cf_vds_no_dataset.h5: a virtual dataset whose source file lacks the dataset"""
import os

import h5py
import netCDF4
import numpy as np

from make_fixtures import NX, NY, NZ, STEPS, TIMES, field

HERE = os.path.dirname(os.path.abspath(__file__))
CF = os.path.join(HERE, "cf")
BAD = os.path.join(HERE, "..", "bad")
os.makedirs(os.path.join(CF, "vds"), exist_ok=True)
os.makedirs(os.path.join(BAD, "fmt_cf_times_files"), exist_ok=True)


def netcdf_4d(path, times, attrs=None):
    """classic_4d.nc's layout (time, z, y, x; float temp), with these times and temp attributes."""
    with netCDF4.Dataset(path, "w", format="NETCDF4") as nc:
        nc.createDimension("time", None)
        nc.createDimension("z", NZ)
        nc.createDimension("y", NY)
        nc.createDimension("x", NX)
        t = nc.createVariable("time", "f8", ("time",))
        t.units = "days since 2000-01-01 00:00:00"
        for axis, n, step, origin in (("x", NX, 0.5, 1.0), ("y", NY, 1.0, -2.0), ("z", NZ, 2.0, 3.5)):
            c = nc.createVariable(axis, "f8", (axis,))
            c[:] = origin + step * np.arange(n)
        v = nc.createVariable("temp", "f4", ("time", "z", "y", "x"))
        for k, a in (attrs or {}).items():
            v.setncattr(k, np.array(a, dtype="f4"))
        for s in range(len(times)):
            t[s] = times[s]
            v[s] = field(s)


netcdf_4d(os.path.join(CF, "range_inverted.nc"), TIMES, {"actual_range": [5.0, 1.0]})
netcdf_4d(os.path.join(CF, "range_not_finite.nc"), TIMES, {"valid_range": [np.nan, np.inf]})
netcdf_4d(os.path.join(BAD, "fmt_cf_time_nan.nc"), [0.0, np.nan, 0.75])
netcdf_4d(os.path.join(BAD, "fmt_cf_time_decreasing.nc"), [0.0, 0.75, 0.25])
netcdf_4d(os.path.join(BAD, "fmt_cf_time_repeated.nc"), [0.0, 0.25, 0.25])


def netcdf_coords(path, x):
    """A 3-D float variable over x, y, z coordinate variables (x as given; y, z float32 in mm)."""
    with netCDF4.Dataset(path, "w", format="NETCDF4_CLASSIC") as nc:
        for axis, n in (("z", NZ), ("y", NY), ("x", NX)):
            nc.createDimension(axis, n)
        nc.createVariable("x", x.dtype, ("x",))[:] = x
        nc.createVariable("y", "f4", ("y",))[:] = (-2e-3 + 1e-3 * np.arange(NY)).astype("f4")
        nc.createVariable("z", "f4", ("z",))[:] = (3.5e-3 + 2e-3 * np.arange(NZ)).astype("f4")
        nc.createVariable("temp", "f4", ("z", "y", "x"))[:] = field(0)


def netcdf_3d(path, data, dtype, attrs):
    """step 0 of the float field's geometry (the coordinates of classic_4d.nc), one variable."""
    with netCDF4.Dataset(path, "w", format="NETCDF4_CLASSIC") as nc:
        for axis, n in (("z", NZ), ("y", NY), ("x", NX)):
            nc.createDimension(axis, n)
        for axis, n, step, origin in (("x", NX, 0.5, 1.0), ("y", NY, 1.0, -2.0), ("z", NZ, 2.0, 3.5)):
            nc.createVariable(axis, "f8", (axis,))[:] = origin + step * np.arange(n)
        fill = attrs.pop("_FillValue", None)
        v = nc.createVariable("temp", dtype, ("z", "y", "x"), fill_value=fill)
        v.set_auto_maskandscale(False)  # the values as given: codes, and the fill value itself
        for k, a in attrs.items():
            v.setncattr(k, a)
        v[:] = data


wall = field(0).copy()
wall[:, :, 11] = -9999.0
netcdf_3d(os.path.join(CF, "fill.nc"), wall, "f4", {"_FillValue": np.float32(-9999.0)})
nan_wall = field(0).copy()
nan_wall[:, :, 11] = np.nan
netcdf_3d(os.path.join(CF, "fill_nan.nc"), nan_wall, "f4", {})
netcdf_3d(os.path.join(CF, "packed.nc"), np.round(field(0) * 8).astype("i2"), "i2", {"scale_factor": np.float32(0.125)})
netcdf_3d(os.path.join(CF, "plain.nc"), field(0), "f4", {})

netcdf_coords(os.path.join(CF, "coords_float32.nc"), (1e-3 + 0.5e-3 * np.arange(NX)).astype("f4"))
uneven = 1.0 + 0.5 * np.arange(NX)
uneven[6:] += 0.25  # one wider cell: a rectilinear axis
netcdf_coords(os.path.join(BAD, "fmt_cf_coords_uneven.nc"), uneven)

# HDF5: the per-file fixture's dataset (spacing, origin) with NetCDF's range attributes.
with h5py.File(os.path.join(CF, "range_inverted.h5"), "w") as f:
    ds = f.create_dataset("density", data=field(0))
    ds.attrs["spacing"] = [0.5, 1.0, 2.0]
    ds.attrs["origin"] = [1.0, -2.0, 3.5]
    ds.attrs["actual_range"] = [5.0, 1.0]
with h5py.File(os.path.join(BAD, "fmt_cf_time_repeated.h5"), "w") as f:
    f.create_dataset("rho", data=np.stack([field(s) for s in range(STEPS)]), chunks=(1, NZ, NY, NX))
    f.create_dataset("time", data=np.array([0.0, 0.25, 0.25]))

# Two 3-D NetCDF files whose times decrease in the order of their names.
for s, t in ((0, 0.5), (1, 0.25)):
    with netCDF4.Dataset(os.path.join(BAD, "fmt_cf_times_files", f"step_{s}.nc"), "w", format="NETCDF4_CLASSIC") as nc:
        nc.createDimension("z", NZ)
        nc.createDimension("y", NY)
        nc.createDimension("x", NX)
        tv = nc.createVariable("time", "f8", ())
        tv.assignValue(t)
        nc.createVariable("density", "f8", ("z", "y", "x"))[:] = field(s, "double")


# Virtual datasets: source.h5:/data holds step 0 of the float field; vds.h5:/rho maps it whole,
# by a name relative to vds.h5 (as h5py writes it when given one).
def vds(path, source_name, source_dataset):
    layout = h5py.VirtualLayout(shape=(NZ, NY, NX), dtype="f4")
    layout[:] = h5py.VirtualSource(source_name, source_dataset, shape=(NZ, NY, NX))
    with h5py.File(path, "w", libver="latest") as f:
        f.create_virtual_dataset("rho", layout, fillvalue=-1.0).attrs["spacing"] = [0.5, 1.0, 2.0]


with h5py.File(os.path.join(CF, "vds", "source.h5"), "w") as f:
    f.create_dataset("data", data=field(0))
    f.create_dataset("other", data=field(1))
cwd = os.getcwd()
os.chdir(os.path.join(CF, "vds"))
vds("vds.h5", "source.h5", "data")
os.chdir(BAD)
vds("fmt_cf_vds_missing.h5", "fmt_cf_vds_nowhere.h5", "data")
vds("fmt_cf_vds_no_dataset.h5", "fmt_cf_vds_source.h5", "absent")
with h5py.File("fmt_cf_vds_source.h5", "w") as f:
    f.create_dataset("data", data=field(0))
os.chdir(cwd)
