#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
# Writes the PLUS-layout sequence files beside this script, from PLUS's description of the
# sequence metafile (FileSequenceFile in PLUS's user manual) and of what PLUS writes for a tracker
# without a video device (ElementType MET_OTHER, DimSize 0 0 N, UltrasoundImageOrientation and
# UltrasoundImageType XX, Seq_FrameNNNN_ImageStatus INVALID). Made by ignav; no PLUS file is copied.
# Run it again only to change the files on purpose: the tests assert their values.
import os
import zlib

here = os.path.dirname(os.path.abspath(__file__))


def header(dims, element_type, extra, compressed=False, compressed_size=None):
    lines = ["ObjectType = Image", "NDims = 3", "AnatomicalOrientation = RAI", "BinaryData = True",
             "BinaryDataByteOrderMSB = False", "CenterOfRotation = 0 0 0",
             "CompressedData = %s" % ("True" if compressed else "False")]
    if compressed_size is not None:
        lines.append("CompressedDataSize = %d" % compressed_size)
    lines += ["DimSize = %d %d %d" % dims, "ElementNumberOfChannels = 1", "ElementSpacing = 1 1 1",
              "ElementType = %s" % element_type, "Kinds = domain domain list", "Offset = 0 0 0",
              "TransformMatrix = 1 0 0 0 1 0 0 0 1"] + extra
    return lines


def frames(count, with_image):
    lines = []
    for k in range(count):
        p = "Seq_Frame%04d_" % k
        lines.append(p + "FrameNumber = %d" % (100 + k))
        lines.append(p + "ReferenceToTrackerTransform = 1 0 0 -20 0 1 0 35.5 0 0 1 -1510 0 0 0 1")
        lines.append(p + "ReferenceToTrackerTransformStatus = OK")
        if k == 1:  # the stylus not seen in the second frame
            lines.append(p + "StylusToTrackerTransform = 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1")
            lines.append(p + "StylusToTrackerTransformStatus = INVALID")
        else:
            lines.append(p + "StylusToTrackerTransform = 0 -1 0 %g 1 0 0 12.25 0 0 1 -1400 0 0 0 1" % (10 + k))
            lines.append(p + "StylusToTrackerTransformStatus = OK")
        lines.append(p + "Timestamp = %.6f" % (3.5 + 0.05 * k))
        lines.append(p + "UnfilteredTimestamp = %.6f" % (3.498 + 0.05 * k))
        lines.append(p + "ImageStatus = %s" % ("OK" if with_image else "INVALID"))
    return lines


# A tracker alone, as PLUS records it.
text = header((0, 0, 3), "MET_OTHER", ["UltrasoundImageOrientation = XX", "UltrasoundImageType = XX"])
text += frames(3, False) + ["ElementDataFile = LOCAL"]
with open(os.path.join(here, "tracker_only.seq.mha"), "w", newline="\n") as f:
    f.write("\n".join(text) + "\n")

# Tracked 4x3 uint8 images, zlib-compressed: pixel i of the whole block is (7 i) mod 256.
pixels = bytes((7 * i) % 256 for i in range(4 * 3 * 3))
packed = zlib.compress(pixels, 6)
text = header((4, 3, 3), "MET_UCHAR", ["UltrasoundImageOrientation = MF", "UltrasoundImageType = BRIGHTNESS"], True, len(packed))
text += frames(3, True) + ["ElementDataFile = LOCAL"]
with open(os.path.join(here, "images_compressed.igs.mha"), "wb") as f:
    f.write(("\n".join(text) + "\n").encode() + packed)

# A tracker alone as a NRRD sequence in its smallest form, as 3D Slicer's Sequences module and PLUS
# read it: NRRD0004 with dimension 3, kinds "domain domain list", sizes 0 0 N, space dimension 2,
# no type, encoding or data, and every per-frame field as a key:=value line.
lines = ["NRRD0004", "dimension: 3", "kinds: domain domain list", "sizes: 0 0 3", "space dimension: 2"]
for k in range(3):
    p = "Seq_Frame%04d_" % k
    lines.append(p + "Timestamp:=%g" % (1.5 + 0.05 * k))
    lines.append(p + "StylusToReferenceTransform:=1 0 0 0 0 1 0 0 0 0 1 %g 0 0 0 1" % (2.5 + 0.75 * k))
    lines.append(p + "StylusToReferenceTransformStatus:=%s" % ("INVALID" if k == 2 else "OK"))
with open(os.path.join(here, "tracker_only_minimal.igs.nrrd"), "w", newline="\n") as f:
    f.write("\n".join(lines) + "\n\n")
