#!/usr/bin/python3
"""Writes the format fixtures of tests/volume/test_formats.cpp with the formats' own tools:
VTK (python3-vtk9) for .vti/.pvd/.vtk, netCDF4 (python3-netcdf4), h5py (python3-h5py), and
plain numpy for BOV, the 4-D NRRD and the reference NRRDs (ref/<type>_<step>.nrrd) that every
reader must reproduce bit for bit. Run from anywhere: /usr/bin/python3 make_fixtures.py
(development time only; the tests read the committed files). Values are multiples of 1/8 or
integers, so that the ranges VTK prints (RangeMin/RangeMax) are exact."""
import json
import os
import shutil

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
NX, NY, NZ = 12, 10, 8          # x fastest; numpy arrays are (z, y, x)
STEPS = 3
TYPES = {"int8": np.int8, "uint8": np.uint8, "int16": np.int16, "uint16": np.uint16,
         "int32": np.int32, "uint32": np.uint32, "float": np.float32, "double": np.float64}
SCALE = {"int8": (-100, 100), "uint8": (0, 200), "int16": (-3000, 3000), "uint16": (0, 60000),
         "int32": (-1000000, 1000000), "uint32": (0, 3000000000), "float": (0, 10), "double": (-5, 5)}
TIMES = [0.0, 0.25, 0.75]


def field(t, name="float"):
    """A blob that moves along x with the step, plus a ramp; quantized to the type."""
    z, y, x = np.meshgrid(np.arange(NZ), np.arange(NY), np.arange(NX), indexing="ij")
    cx = 3 + 3 * t
    f = np.exp(-((x - cx) ** 2 + (y - 5) ** 2 + (z - 4) ** 2) / 8.0) + 0.02 * x + 0.01 * z
    lo, hi = SCALE[name]
    v = lo + (hi - lo) * f / 1.5
    if TYPES[name] in (np.float32, np.float64):
        v = np.round(v * 8) / 8
    else:
        v = np.clip(np.round(v), lo, hi)
    return v.astype(TYPES[name])


def write_nrrd(path, a, extra=""):
    names = {np.int8: "int8", np.uint8: "uint8", np.int16: "int16", np.uint16: "uint16",
             np.int32: "int32", np.uint32: "uint32", np.float32: "float", np.float64: "double"}
    dims = " ".join(str(s) for s in reversed(a.shape))
    head = (f"NRRD0005\ntype: {names[a.dtype.type]}\ndimension: {a.ndim}\nsizes: {dims}\n"
            f"encoding: raw\nendian: little\n{extra}\n")
    with open(path, "wb") as f:
        f.write(head.encode())
        f.write(a.astype(a.dtype.newbyteorder("<")).tobytes())


def fresh(d):
    p = os.path.join(HERE, d)
    shutil.rmtree(p, ignore_errors=True)
    os.makedirs(p)
    return p


def refs():
    d = fresh("ref")
    for name in TYPES:
        for s in range(STEPS):
            write_nrrd(os.path.join(d, f"{name}_{s}.nrrd"), field(s, name), "spacings: 0.5 1 2\n")


def vtk_image(arrays, active=None):
    import vtk
    from vtk.util import numpy_support as ns
    img = vtk.vtkImageData()
    img.SetDimensions(NX, NY, NZ)
    img.SetSpacing(0.5, 1.0, 2.0)
    img.SetOrigin(1.0, -2.0, 3.5)
    for n, a in arrays:
        va = ns.numpy_to_vtk(a.reshape(NZ * NY * NX, -1) if a.ndim == 4 else a.ravel(), deep=1)
        va.SetName(n)
        img.GetPointData().AddArray(va)
    if active:
        img.GetPointData().SetActiveScalars(active)
    return img


def write_vti(path, img, mode="appended", encode=True, zlib=True, header64=False, big=False):
    import vtk
    w = vtk.vtkXMLImageDataWriter()
    w.SetFileName(path)
    w.SetInputData(img)
    {"ascii": w.SetDataModeToAscii, "binary": w.SetDataModeToBinary, "appended": w.SetDataModeToAppended}[mode]()
    w.SetEncodeAppendedData(1 if encode else 0)
    if zlib:
        w.SetCompressorTypeToZLib()
        w.SetBlockSize(256)  # several blocks per array even at this size
    else:
        w.SetCompressorTypeToNone()
    w.SetHeaderTypeToUInt64() if header64 else w.SetHeaderTypeToUInt32()
    w.SetByteOrderToBigEndian() if big else w.SetByteOrderToLittleEndian()
    assert w.Write() == 1, path


def vti():
    d = fresh("vti")
    # Every layout VTK writes, for float data: ascii; inline base64; appended raw and base64;
    # each with and without zlib, UInt32 and UInt64 headers, both byte orders.
    img = vtk_image([("rho", field(0))], "rho")
    write_vti(os.path.join(d, "ascii.vti"), img, mode="ascii")
    for mode, enc in (("binary", True), ("appended", False), ("appended", True)):
        for z in (False, True):
            for h64 in (False, True):
                for big in (False, True):
                    tag = f"{mode}{'-raw' if mode == 'appended' and not enc else ''}{'-b64' if mode == 'appended' and enc else ''}"
                    tag += f"_{'zlib' if z else 'none'}_{'u64' if h64 else 'u32'}_{'be' if big else 'le'}"
                    write_vti(os.path.join(d, tag + ".vti"), img, mode, enc, z, h64, big)
    # Every scalar type: appended raw zlib little endian, and inline base64 big endian.
    for name in TYPES:
        ti = vtk_image([("v", field(0, name))])
        write_vti(os.path.join(d, f"type_{name}.vti"), ti, "appended", False, True)
        write_vti(os.path.join(d, f"type_{name}_be.vti"), ti, "binary", True, False, False, True)
    # Several arrays: a scalar and a 3-component vector (components: rho, 2 rho, -rho).
    r = field(0)
    vec = np.stack([r, 2 * r, -r], axis=-1).astype(np.float32)
    write_vti(os.path.join(d, "multi.vti"), vtk_image([("velocity", vec), ("rho", r)], "rho"))


def collections():
    d = fresh("pvd")
    entries = []
    for s in range(STEPS):
        n = f"flow_{s}.vti"
        write_vti(os.path.join(d, n), vtk_image([("rho", field(s))], "rho"))  # VTK's defaults: zlib, base64 appended
        entries.append((TIMES[s], n))
    order = [2, 0, 1]  # the files are listed out of time order: the reader sorts by time
    with open(os.path.join(d, "flow.pvd"), "w") as f:
        f.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n')
        for i in order:
            f.write(f'    <DataSet timestep="{entries[i][0]}" group="" part="0" file="{entries[i][1]}"/>\n')
        f.write("  </Collection>\n</VTKFile>\n")
    with open(os.path.join(d, "flow.vti.series"), "w") as f:
        json.dump({"file-series-version": "1.0",
                   "files": [{"name": entries[i][1], "time": entries[i][0]} for i in order]}, f, indent=1)


def legacy():
    import vtk
    d = fresh("legacy")
    for s in range(STEPS):
        img = vtk_image([("rho", field(s))], "rho")
        for binary in (True, False):
            w = vtk.vtkStructuredPointsWriter()
            w.SetFileName(os.path.join(d, f"{'bin' if binary else 'ascii'}_{s}.vtk"))
            w.SetInputData(img)
            w.SetFileTypeToBinary() if binary else w.SetFileTypeToASCII()
            assert w.Write() == 1
    for name in ("uint8", "int16", "double"):
        img = vtk_image([("v", field(0, name))], "v")
        w = vtk.vtkStructuredPointsWriter()
        w.SetFileName(os.path.join(d, f"type_{name}.vtk"))
        w.SetInputData(img)
        w.SetFileTypeToBinary()
        assert w.Write() == 1
    two = vtk_image([("pressure", field(1)), ("rho", field(0))], "pressure")
    w = vtk.vtkStructuredPointsWriter()
    w.SetFileName(os.path.join(d, "two_arrays.vtk"))
    w.SetInputData(two)
    w.SetFileTypeToBinary()
    assert w.Write() == 1


def netcdf():
    import netCDF4
    d = fresh("netcdf")
    # 4-D, time first (unlimited), classic format, with coordinates and CF time units.
    for fmt, fname, name, zlib in (("NETCDF3_CLASSIC", "classic_4d.nc", "float", False),
                                   ("NETCDF4", "nc4_4d.nc", "int16", True)):
        with netCDF4.Dataset(os.path.join(d, fname), "w", format=fmt) as nc:
            nc.createDimension("time", None)
            nc.createDimension("z", NZ)
            nc.createDimension("y", NY)
            nc.createDimension("x", NX)
            t = nc.createVariable("time", "f8", ("time",))
            t.units = "days since 2000-01-01 00:00:00"
            for axis, n, step, origin in (("x", NX, 0.5, 1.0), ("y", NY, 1.0, -2.0), ("z", NZ, 2.0, 3.5)):
                c = nc.createVariable(axis, "f8", (axis,))
                c[:] = origin + step * np.arange(n)
            v = nc.createVariable("temp", TYPES[name], ("time", "z", "y", "x"), zlib=zlib)
            v.long_name = "temperature"
            other = nc.createVariable("salt", "f4", ("time", "z", "y", "x"))
            for s in range(STEPS):
                t[s] = TIMES[s]
                v[s] = field(s, name)
                other[s] = field(s)
    # 3-D per file, a directory of them, each with its time.
    dd = fresh("netcdf/per_file")
    for s in range(STEPS):
        with netCDF4.Dataset(os.path.join(dd, f"step_{s}.nc"), "w", format="NETCDF4_CLASSIC") as nc:
            nc.createDimension("z", NZ)
            nc.createDimension("y", NY)
            nc.createDimension("x", NX)
            t = nc.createVariable("time", "f8", ())
            t.units = "seconds since 2020-01-01"
            t.assignValue(TIMES[s])
            for axis, n, step, origin in (("x", NX, 0.5, 1.0), ("y", NY, 1.0, -2.0), ("z", NZ, 2.0, 3.5)):
                c = nc.createVariable(axis, "f8", (axis,))
                c[:] = origin + step * np.arange(n)
            v = nc.createVariable("density", "f8", ("z", "y", "x"))
            v[:] = field(s, "double")


def hdf5():
    import h5py
    d = fresh("hdf5")
    dd = fresh("hdf5/per_file")
    for s in range(STEPS):
        with h5py.File(os.path.join(dd, f"dump_{s:04d}.h5"), "w") as f:
            g = f.create_group("fields")
            ds = g.create_dataset("density", data=field(s))  # contiguous
            ds.attrs["spacing"] = [0.5, 1.0, 2.0]
            ds.attrs["origin"] = [1.0, -2.0, 3.5]
            f.attrs["time"] = TIMES[s]
            g.create_dataset("pressure", data=field(s, "double"))
    with h5py.File(os.path.join(d, "chunked_4d.h5"), "w") as f:
        data = np.stack([field(s, "uint16") for s in range(STEPS)])
        u = f.create_dataset("/sim/u", data=data, chunks=(1, 4, 5, 6), compression="gzip", shuffle=True)
        u.attrs["spacing"] = [0.5, 1.0, 2.0]
        f.create_dataset("/sim/time", data=np.array(TIMES))
    with h5py.File(os.path.join(d, "big_endian.h5"), "w") as f:
        f.create_dataset("v", data=field(0, "int16").astype(">i2")).attrs["spacing"] = [0.5, 1.0, 2.0]


def bov():
    d = fresh("bov")
    for s in range(STEPS):
        a = field(s)
        big = s == 1  # one step big endian
        a.astype(">f4" if big else "<f4").tofile(os.path.join(d, f"rho_{s}.dat"))
        with open(os.path.join(d, f"rho_{s}.bov"), "w") as f:
            f.write(f"# VisIt BOV header\nTIME: {TIMES[s]}\nDATA_FILE: rho_{s}.dat\n"
                    f"DATA_SIZE: {NX} {NY} {NZ}\nDATA_FORMAT: FLOAT\nVARIABLE: rho\n"
                    f"DATA_ENDIAN: {'BIG' if big else 'LITTLE'}\nCENTERING: zonal\n"
                    f"BRICK_ORIGIN: 1 -2 3.5\nBRICK_SIZE: {NX * 0.5} {NY * 1.0} {NZ * 2.0}\n")


def nrrd4d():
    d = fresh("nrrd4d")
    data = np.stack([field(s) for s in range(STEPS)])  # (t, z, y, x): time is the slowest axis, the last in NRRD
    write_nrrd(os.path.join(d, "flow.nrrd"), data,
               "kinds: space space space time\nspacings: 0.5 1 2 0.25\naxis mins: NaN NaN NaN 0\n")
    write_nrrd(os.path.join(d, "no_kinds.nrrd"), data, "spacings: 0.5 1 2 NaN\n")


if __name__ == "__main__":
    refs()
    vti()
    collections()
    legacy()
    netcdf()
    hdf5()
    bov()
    nrrd4d()
