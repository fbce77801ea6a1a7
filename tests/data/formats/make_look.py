#!/usr/bin/python3
"""Writes the fixtures of how the picture looks (issue 27: masks, log scale, captions, time
units; tests/app/test_look.cpp) with netCDF4 and h5py, as other programs write them (not tvvr).
Development time only; the tests read the committed files.
  look/masked_block.nc   16^3 `rho`: a smooth field, a cube of zeros [3, 13)^3 inside it, and in
                         that cube a block [5, 11)^3 of _FillValue -1e30 (masked)
  look/zero_block.nc     the same with the block's voxels 0 (empty space where the map is clear)
  look/fraction.nc       `Y_OH`, a mass fraction over (time, z, y, x), 16^3: 1e-12 everywhere but
                         a ball of radius 4 at the centre, 1e-8 in step 0 and 1e-2 in step 1 (the
                         range 1e-12 .. 1e-2: linear puts the 1e-8 ball at 1e-6 of it)
  look/fraction_zero.nc  step 0 of fraction.nc with its plane z = 0 set to 0 (no logarithm)
  look/temperature.nc    `T` in K over (time, z, y, x), 12x10x8, times 0 and 0.0004 in
                         "seconds since 2020-01-01 00:00:00"
  look/fields.h5         /fields/density (12x10x8 float) with a `units` attribute "kg/m^3" (h5py's
                         variable-length string)"""
import os

import h5py
import netCDF4
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
LOOK = os.path.join(HERE, "look")
os.makedirs(LOOK, exist_ok=True)
N = 16


def grid(n=N):
    return np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij")  # z, y, x


def netcdf_3d(path, name, data, fill=None, units=None):
    with netCDF4.Dataset(path, "w", format="NETCDF4_CLASSIC") as nc:
        for axis, n in zip(("z", "y", "x"), data.shape):
            nc.createDimension(axis, n)
        v = nc.createVariable(name, "f4", ("z", "y", "x"), fill_value=fill)
        v.set_auto_maskandscale(False)  # the values as given, the fill value itself included
        if units:
            v.units = units
        v[:] = data


def netcdf_4d(path, name, steps, times, time_units, units=None):
    with netCDF4.Dataset(path, "w", format="NETCDF4") as nc:
        nc.createDimension("time", None)
        for axis, n in zip(("z", "y", "x"), steps[0].shape):
            nc.createDimension(axis, n)
        t = nc.createVariable("time", "f8", ("time",))
        t.units = time_units
        v = nc.createVariable(name, "f4", ("time", "z", "y", "x"))
        if units:
            v.units = units
        for s, (data, time) in enumerate(zip(steps, times)):
            t[s] = time
            v[s] = data


z, y, x = grid()
smooth = (1.0 + 4.0 * np.exp(-((x - 8) ** 2 + (y - 8) ** 2) / 30.0) * (0.5 + z / 30.0)).astype("f4")
inside = (x >= 3) & (x < 13) & (y >= 3) & (y < 13) & (z >= 3) & (z < 13)
block = (x >= 5) & (x < 11) & (y >= 5) & (y < 11) & (z >= 5) & (z < 11)
base = np.where(inside, 0.0, smooth).astype("f4")
netcdf_3d(os.path.join(LOOK, "zero_block.nc"), "rho", base)
netcdf_3d(os.path.join(LOOK, "masked_block.nc"), "rho", np.where(block, -1e30, base).astype("f4"), fill=np.float32(-1e30))

ball = (x - 7.5) ** 2 + (y - 7.5) ** 2 + (z - 7.5) ** 2 <= 16
steps = [np.where(ball, v, 1e-12).astype("f4") for v in (1e-8, 1e-2)]
netcdf_4d(os.path.join(LOOK, "fraction.nc"), "Y_OH", steps, [0.0, 1.0], "seconds since 2020-01-01 00:00:00", "1")
with_zero = steps[0].copy()
with_zero[0] = 0.0
netcdf_3d(os.path.join(LOOK, "fraction_zero.nc"), "Y_OH", with_zero)

z, y, x = np.meshgrid(np.arange(8), np.arange(10), np.arange(12), indexing="ij")
temps = [(300.0 + 50.0 * np.exp(-((x - 3 - 4 * s) ** 2 + (y - 5) ** 2 + (z - 4) ** 2) / 8.0)).astype("f4") for s in (0, 1)]
netcdf_4d(os.path.join(LOOK, "temperature.nc"), "T", temps, [0.0, 0.0004], "seconds since 2020-01-01 00:00:00", "K")

with h5py.File(os.path.join(LOOK, "fields.h5"), "w") as f:
    ds = f.create_dataset("fields/density", data=temps[0] / 300.0)
    ds.attrs["units"] = "kg/m^3"
