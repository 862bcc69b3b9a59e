"""Run by ParaView's pvpython: open a run's XDMF sidecar as a user would, go to one snapshot's
time, and print what ParaView sees (point count, the radius and velocity arrays, the contact and
bond networks) as JSON on stdout.

    pvpython read_snapshot.py RUN.xmf TIME
"""
import json
import sys

from paraview import servermanager
from paraview.simple import UpdatePipeline, XDMFReader
from vtkmodules.util.numpy_support import vtk_to_numpy

path, time = sys.argv[1], float(sys.argv[2])
reader = XDMFReader(FileNames=[path])
UpdatePipeline(time=time, proxy=reader)
data = servermanager.Fetch(reader)
out = {"times": list(reader.TimestepValues), "blocks": {}}
it = data.NewIterator()
it.InitTraversal()
while not it.IsDoneWithTraversal():
    block = it.GetCurrentDataObject()
    name = it.GetCurrentMetaData().Get(data.NAME())
    entry = {"points": block.GetNumberOfPoints(), "cells": block.GetNumberOfCells()}
    pd, cd = block.GetPointData(), block.GetCellData()
    for k in range(pd.GetNumberOfArrays()):
        entry.setdefault("point_arrays", {})[pd.GetArrayName(k)] = vtk_to_numpy(pd.GetArray(k)).tolist()
    for k in range(cd.GetNumberOfArrays()):
        entry.setdefault("cell_arrays", {})[cd.GetArrayName(k)] = vtk_to_numpy(cd.GetArray(k)).tolist()
    if block.GetNumberOfCells() and block.GetCellType(0) in (3, 4):  # VTK_LINE, VTK_POLY_LINE: the end points
        ends = []
        for c in range(block.GetNumberOfCells()):
            ids = block.GetCell(c).GetPointIds()
            ends.append([ids.GetId(0), ids.GetId(1)])
        entry["line_ends"] = ends
    out["blocks"][name] = entry
    it.GoToNextItem()
print("JSON" + json.dumps(out))
