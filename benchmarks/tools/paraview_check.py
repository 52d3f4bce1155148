"""Opens impm's output as a ParaView user would and prints what ParaView sees.

    pvbatch benchmarks/tools/paraview_check.py OUTPUT_DIRECTORY [OUTPUT_DIRECTORY ...]

Needs ParaView's Python (Debian: apt-get install paraview python3-paraview; not a
dependency of the build or the tests). For each directory it opens the time
series there (particles.pvd / grid.pvd for vtu, particles.xdmf / grid.xdmf for
hdf5, with ParaView's readers) and prints, per series: the times, and at the
last time the numbers of points and cells, the point and cell arrays with their
components and VTK types. On the grid it then integrates the cells' area or
volume (a cell whose vertices were in the wrong order would be twisted) and does what doc/output.md says a
user does: Threshold of cell_type in [0.5, 1.5] (the fluid cells) on the cell
data as written, and Contour of level_set = 0 after Cell Data to Point Data (the
free surface), printing the cells and points of each. Two directories of the
same run in vtu and hdf5 can then be compared line by line (the HDF5 grid has
the rank boundaries' vertices once per rank, as the VTU pieces have).
"""
import os
import sys

from paraview import servermanager
from paraview.simple import (CellDatatoPointData, Contour, IntegrateVariables,
                             OpenDataFile, Threshold)


def fetch(source, time):
    source.UpdatePipeline(time)
    data = servermanager.Fetch(source)
    # A multiblock (the pvd of several pieces, the XDMF collection) merged to one count.
    if data.IsA("vtkMultiBlockDataSet") or data.IsA("vtkCompositeDataSet"):
        it = data.NewIterator()
        it.InitTraversal()
        blocks = []
        while not it.IsDoneWithTraversal():
            blocks.append(it.GetCurrentDataObject())
            it.GoToNextItem()
        return blocks
    return [data]


def arrays(blocks, kind):
    out = {}
    for b in blocks:
        attributes = b.GetPointData() if kind == "point" else b.GetCellData()
        for i in range(attributes.GetNumberOfArrays()):
            a = attributes.GetArray(i)
            out[a.GetName()] = (a.GetNumberOfComponents(), a.GetDataTypeAsString())
    return out


def counts(blocks):
    return (sum(b.GetNumberOfPoints() for b in blocks),
            sum(b.GetNumberOfCells() for b in blocks))


def report(path, grid):
    reader = OpenDataFile(path)
    times = list(reader.TimestepValues) if hasattr(reader, "TimestepValues") else []
    last = times[-1] if times else 0.0
    print("  %s: %d times %s" % (os.path.basename(path), len(times),
                                 " ".join("%g" % t for t in times[:4]) +
                                 (" ... %g" % last if len(times) > 4 else "")))
    blocks = fetch(reader, last)
    n_points, n_cells = counts(blocks)
    print("    at t = %g: %d points, %d cells" % (last, n_points, n_cells))
    for kind in ("point", "cell"):
        for name, (components, vtk_type) in sorted(arrays(blocks, kind).items()):
            print("    %s array %-16s %d component(s), %s" % (kind, name, components, vtk_type))
    if not grid:
        return
    # The cells' total area (2D) or volume (3D): a cell of the wrong vertex
    # order would be twisted and count less.
    total = fetch(IntegrateVariables(Input=reader), last)[0].GetCellData()
    for measure in ("Area", "Volume"):
        if total.GetArray(measure) is not None and total.GetArray(measure).GetValue(0) != 0:
            print("    IntegrateVariables: %s %.6g" % (measure, total.GetArray(measure).GetValue(0)))
    cell_arrays = arrays(blocks, "cell")
    if "cell_type" in cell_arrays:
        fluid = Threshold(Input=reader, Scalars=["CELLS", "cell_type"])
        if hasattr(fluid, "LowerThreshold"):
            fluid.LowerThreshold, fluid.UpperThreshold = 0.5, 1.5
        else:
            fluid.ThresholdRange = [0.5, 1.5]
        print("    Threshold cell_type in [0.5, 1.5]: %d cells" % counts(fetch(fluid, last))[1])
    if "level_set" in cell_arrays:
        smooth = CellDatatoPointData(Input=reader)
        surface = Contour(Input=smooth, ContourBy=["POINTS", "level_set"], Isosurfaces=[0.0])
        p, c = counts(fetch(surface, last))
        print("    Contour level_set = 0 (after Cell Data to Point Data): %d points, %d cells" % (p, c))


def main(directories):
    if not directories:
        sys.exit(__doc__)
    for directory in directories:
        print(directory)
        found = False
        for name, grid in (("particles.pvd", False), ("grid.pvd", True),
                           ("particles.xdmf", False), ("grid.xdmf", True)):
            path = os.path.join(directory, name)
            if os.path.exists(path):
                found = True
                report(path, grid)
        if not found:
            print("  no particles.pvd, grid.pvd, particles.xdmf or grid.xdmf")


main(sys.argv[1:])
