"""Opens a Tumbler trajectory.xdmf with ParaView's Xdmf3 reader (as a user would) and prints,
as one JSON line: the time steps, the number of points at each, the point arrays with their
component counts, the blocks of the last time step as Xdmf3 Reader T names them (name, points,
cells, bounds: the particles and each mesh wall; Reader S makes them unnamed pieces), and the output size of the Tensor Glyph filter that
docs/output.md recommends. Run: pvpython --force-offscreen-rendering pv_check.py trajectory.xdmf
"""
import json
import os
import re
import sys

from paraview import servermanager
from paraview.simple import TensorGlyph, Xdmf3ReaderS, Xdmf3ReaderT


def named_datasets(obj):
    """(block name or "", dataset) for the leaf datasets of a (possibly composite) VTK object."""
    if obj is None:
        return []
    if obj.IsA("vtkCompositeDataSet"):
        out = []
        it = obj.NewIterator()
        it.InitTraversal()
        while not it.IsDoneWithTraversal():
            name = ""
            if it.HasCurrentMetaData():
                meta = it.GetCurrentMetaData()
                if meta.Has(obj.NAME()):
                    name = meta.Get(obj.NAME())
            out.append((name, it.GetCurrentDataObject()))
            it.GoToNextItem()
        return out
    return [("", obj)]


def datasets(obj):
    """The leaf datasets of a (possibly composite) VTK data object."""
    return [d for _, d in named_datasets(obj)]


def main(path):
    # An absolute name: ParaView 5.11's Xdmf3 reader resolves the HDF5 file against the XDMF
    # path's directory and fails for a bare "trajectory.xdmf".
    reader = Xdmf3ReaderS(FileName=[os.path.abspath(path)])
    reader.UpdatePipelineInformation()
    times = list(reader.TimestepValues) if reader.TimestepValues else []
    points, arrays = [], {}
    for t in times:
        reader.UpdatePipeline(t)
        data = servermanager.Fetch(reader)
        n = 0
        for d in datasets(data):
            n += d.GetNumberOfPoints()
            pd = d.GetPointData()
            for i in range(pd.GetNumberOfArrays()):
                a = pd.GetArray(i)
                arrays[a.GetName()] = a.GetNumberOfComponents()
        points.append(n)
    blocks = []
    if times:
        # Reader T names a time step's blocks "<grid name>[<step>]".
        named = Xdmf3ReaderT(FileName=[os.path.abspath(path)])
        named.UpdatePipelineInformation()
        named.UpdatePipeline(times[-1])
        blocks = [{"name": re.sub(r"\[\d+\]$", "", name), "points": d.GetNumberOfPoints(),
                   "cells": d.GetNumberOfCells(), "bounds": list(d.GetBounds())}
                  for name, d in named_datasets(servermanager.Fetch(named))]
    # The steps of docs/output.md "Viewing in ParaView": Tensor Glyph, sphere glyph, scale
    # factor 2 (the sphere source has radius 0.5), coloured by species.
    glyph_points, glyph_arrays = -1, []
    if times:
        glyph = TensorGlyph(Input=reader, GlyphType="Sphere")
        glyph.Tensors = ["POINTS", "shape_tensor"]
        glyph.Scalars = ["POINTS", "species"]
        glyph.ScaleFactor = 2.0
        glyph.UpdatePipeline(times[-1])
        out = datasets(servermanager.Fetch(glyph))
        glyph_points = sum(d.GetNumberOfPoints() for d in out)
        for d in out:
            pd = d.GetPointData()
            glyph_arrays += [pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())]
    print("PVCHECK " + json.dumps({"times": times, "points": points, "arrays": arrays, "blocks": blocks,
                                   "glyph_points": glyph_points, "glyph_arrays": sorted(set(glyph_arrays))}))


if __name__ == "__main__":
    main(sys.argv[1])
