"""Opens a Tumbler trajectory.xdmf with ParaView's Xdmf3 reader (as a user would) and prints,
as one JSON line: the time steps, the number of points at each, the point arrays with their
component counts, and the output size of the Tensor Glyph filter that docs/output.md
recommends. Run: pvpython --force-offscreen-rendering pv_check.py trajectory.xdmf
"""
import json
import os
import sys

from paraview import servermanager
from paraview.simple import TensorGlyph, Xdmf3ReaderS


def datasets(obj):
    """The leaf datasets of a (possibly composite) VTK data object."""
    if obj is None:
        return []
    if obj.IsA("vtkCompositeDataSet"):
        out = []
        it = obj.NewIterator()
        it.InitTraversal()
        while not it.IsDoneWithTraversal():
            out.append(it.GetCurrentDataObject())
            it.GoToNextItem()
        return out
    return [obj]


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
    glyph_points = -1
    if times:
        glyph = TensorGlyph(Input=reader, GlyphType="Sphere")
        glyph.Tensors = ["POINTS", "shape_tensor"]
        glyph.UpdatePipeline(times[-1])
        glyph_points = sum(d.GetNumberOfPoints() for d in datasets(servermanager.Fetch(glyph)))
    print("PVCHECK " + json.dumps({"times": times, "points": points, "arrays": arrays,
                                   "glyph_points": glyph_points}))


if __name__ == "__main__":
    main(sys.argv[1])
