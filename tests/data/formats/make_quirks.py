#!/usr/bin/python3
"""Writes vti_quirks/: valid .vti files that differ from a plain fixture beside this script only
in how they are written (CRLF line ends, base64 in CRLF lines, a second array of the first's
name, a comment that mentions <AppendedData before the data). Each must render the frames of the
plain file it comes from (tests/app/test_formats_render.cpp). Development time only; the tests
read the committed files."""
import os
import re

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "vti_quirks")
os.makedirs(OUT, exist_ok=True)


def src(rel):
    return open(os.path.join(HERE, rel), "rb").read()


def put(name, data):
    with open(os.path.join(OUT, name), "wb") as f:
        f.write(data)


def crlf(b):
    return b.replace(b"\r\n", b"\n").replace(b"\n", b"\r\n")


asc = src("vti/ascii.vti")
# Inline ASCII with CRLF: pugixml normalises the text's CRLF to LF; the values as written count.
put("ascii_crlf.vti", crlf(asc))
# Inline base64 (zlib blocks) with CRLF line ends around the data.
put("base64_zlib_crlf.vti", crlf(src("vti/binary_zlib_u32_le.vti")))
# Inline base64 (no compression) broken into CRLF lines of 76 characters, as MIME writes it.
b64 = src("vti/binary_none_u32_le.vti")
m = re.search(rb'(format="binary"[^>]*>)\s*([A-Za-z0-9+/=]+)\s*(</DataArray>)', b64)
wrapped = b"\r\n".join(m.group(2)[i:i + 76] for i in range(0, len(m.group(2)), 76))
put("base64_lines_crlf.vti", crlf(b64[:m.start(2)] + b"\n" + wrapped + b"\n" + b64[m.end(2):]))
# Two arrays named rho: the first is the data (VTK's reader and ParaView take the first); the
# second holds other values, so taking it renders another picture.
first_end = asc.index(b"</DataArray>") + len(b"</DataArray>")
second = (b'\n      <DataArray type="Float32" Name="rho" format="ascii" RangeMin="7" RangeMax="9">\n        ' +
          b" ".join([b"9", b"7"] * 480) + b"\n      </DataArray>")
put("two_arrays_one_name.vti", asc[:first_end] + second + asc[first_end:])
# A comment that mentions <AppendedData before the data (and one inside the PointData).
app = src("vti/appended-raw_none_u32_le.vti")
head = app.index(b">", app.index(b"<VTKFile")) + 1
app = app[:head] + b'\n  <!-- the values follow in <AppendedData encoding="raw"> below -->' + app[head:]
pd = app.index(b"<PointData")
app = app[:pd] + b"<!-- <AppendedData> -->" + app[pd:]
put("comment_mentions_appended.vti", app)
