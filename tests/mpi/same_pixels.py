#!/usr/bin/python3
"""same_pixels.py A.exr B.exr - exit 0 when the two images have the same channels and every
pixel of every channel (values and variance layer) is the same float, bit for bit; 1 otherwise.
For files whose headers differ (the EXR records the command line) but whose pixels must not."""
import sys

import numpy as np
import OpenImageIO as oiio

a, b = (oiio.ImageBuf(p) for p in sys.argv[1:3])
pa, pb = a.get_pixels(oiio.FLOAT), b.get_pixels(oiio.FLOAT)
same = (list(a.spec().channelnames) == list(b.spec().channelnames) and pa.shape == pb.shape
        and (pa.view(np.uint32) == pb.view(np.uint32)).all())
sys.exit(0 if same else 1)
