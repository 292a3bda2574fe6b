"""Field snapshots for ParaView: the background as one XDMF time series per run, each body as
VTU point clouds gathered by a ``.pvd`` collection with time values (``docs/paraview.md``).

Layout of ``RUN_DIR/fields``::

    background.xdmf            every background snapshot of the run, with its time
    background.h5              the data of the first segment ...
    background_from<step>.h5   ... and of each restarted one (a restart appends to the XDMF)
    <body>.pvd                 every snapshot of the body, with its time
    <body>_<step>.vtu          one point cloud per snapshot
    snapshots.json             the index the XDMF and .pvd files are written from

Vectors have three components (z = 0 in 2D), as ParaView's Warp By Vector and Glyph need. Units
(:func:`.columns.field_unit`) are an attribute ``units`` of each HDF5 dataset and one
``Information`` element per field in the XDMF; VTU has no place for them.

A restarted run continues the index: snapshots of earlier segments at or after the first step it
writes are dropped (they belong to the abandoned continuation), so the XDMF and the .pvd files
always describe one history. The index, XDMF and .pvd files are rewritten (to a temporary file,
then renamed) after every snapshot, so a killed run keeps everything written so far.
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

from .columns import field_unit

log = logging.getLogger(__name__)

INDEX = "snapshots.json"
XINCLUDE = "http://www.w3.org/2001/XInclude"
#: XDMF names of meshio cell types the background may use
XDMF_TOPOLOGY = {"quad": "Quadrilateral", "triangle": "Triangle", "hexahedron": "Hexahedron"}


def as_3d(values: np.ndarray) -> np.ndarray:
    """Points or vectors of a 2D run padded with z = 0; anything else unchanged."""
    values = np.asarray(values)
    if values.ndim == 2 and values.shape[1] == 2:
        return np.column_stack([values, np.zeros(len(values), values.dtype)])
    return values


class FieldWriter:
    """Writes the snapshots of one run segment; ``suffix`` (``"_from<step>"``) marks a segment
    that continues an earlier one (a restart), whose index it extends."""

    def __init__(self, directory: Path, suffix: str = ""):
        self.directory = Path(directory) / "fields"
        self.directory.mkdir(parents=True, exist_ok=True)
        self.segment = suffix
        self.h5_name = f"background{suffix}.h5"
        index = self.directory / INDEX
        self.snapshots: list[dict] = []
        if suffix and index.exists():
            # an earlier try of this same segment (a restart from the same checkpoint) is
            # replaced: its HDF5 file is about to be rewritten
            self.snapshots = [s for s in json.loads(index.read_text())["snapshots"]
                              if s["segment"] != suffix]
        self._h5 = None
        self._mesh: dict | None = None   # cell type, point count, cell shape and dtype

    def write(self, step: int, t: float, background, bodies: dict) -> None:
        import meshio

        self.snapshots = [s for s in self.snapshots if s["step"] < step]
        entry = {"step": int(step), "t": float(t), "segment": self.segment, "h5": None,
                 "bodies": {}}
        if background is not None:
            entry["fields"] = self._write_background(step, background.field_mesh())
            entry["h5"] = self.h5_name
        for name, solid in bodies.items():
            data = {k: as_3d(v) for k, v in solid.point_data().items()}
            pts = as_3d(solid.positions())
            file = f"{name}_{step:07d}.vtu"
            meshio.write(str(self.directory / file), meshio.Mesh(
                pts, [("vertex", np.arange(len(pts))[:, None])], point_data=data))
            entry["bodies"][name] = file
        self.snapshots.append(entry)
        self._write_indexes()
        log.debug("fields written at step %d, t = %.6g", step, t)

    def _write_background(self, step: int, mesh) -> dict:
        """Write one snapshot's point data; returns {field: shape, dtype, units}."""
        import h5py

        if self._h5 is None:
            self._h5 = h5py.File(self.directory / self.h5_name, "w")
        if self._mesh is None:
            block = mesh.cells[0]
            self._h5.create_dataset("mesh/points", data=as_3d(mesh.points)).attrs["units"] = "m"
            self._h5.create_dataset("mesh/cells", data=block.data)
            self._h5["mesh"].attrs["cell_type"] = block.type
            self._mesh = {"cell_type": block.type, "points": len(mesh.points),
                          "cells": block.data.shape, "cell_dtype": block.data.dtype.str}
        group = f"step_{step:07d}"
        if group in self._h5:             # the end of a run written twice: keep the last
            del self._h5[group]
        fields = {}
        for name, values in mesh.point_data.items():
            values = as_3d(values)
            unit = field_unit(name)
            self._h5.create_dataset(f"{group}/{name}", data=values).attrs["units"] = unit
            fields[name] = {"shape": list(values.shape), "dtype": values.dtype.str, "units": unit}
        self._h5.flush()
        return fields

    def _write_indexes(self) -> None:
        _replace(self.directory / INDEX, json.dumps({"snapshots": self.snapshots}, indent=1))
        background = [s for s in self.snapshots if s["h5"]]
        if background:
            mesh = self._mesh_of(background[0])
            _replace(self.directory / "background.xdmf", xdmf_text(background, mesh))
        for body in dict.fromkeys(b for s in self.snapshots for b in s["bodies"]):
            _replace(self.directory / f"{body}.pvd", pvd_text(
                [(s["t"], s["bodies"][body]) for s in self.snapshots if body in s["bodies"]]))

    def _mesh_of(self, snapshot: dict) -> dict:
        """The mesh description of the segment file that holds ``snapshot`` (this segment's or
        an earlier one's, read back from its HDF5 file)."""
        if snapshot["h5"] == self.h5_name and self._mesh is not None:
            return {**self._mesh, "h5": self.h5_name}
        import h5py

        with h5py.File(self.directory / snapshot["h5"], "r") as f:
            cells = f["mesh/cells"]
            return {"cell_type": str(f["mesh"].attrs["cell_type"]),
                    "points": len(f["mesh/points"]), "cells": cells.shape,
                    "cell_dtype": cells.dtype.str, "h5": snapshot["h5"]}

    def close(self) -> None:
        if self._h5 is not None:
            self._h5.close()
            self._h5 = None


def _replace(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _data_item(parent, h5_path: str, shape, dtype: str):
    kind = np.dtype(dtype)
    item = ET.SubElement(parent, "DataItem", DataType="Float" if kind.kind == "f" else "Int",
                         Dimensions=" ".join(str(n) for n in shape), Format="HDF",
                         Precision=str(kind.itemsize))
    item.text = h5_path
    return item


def xdmf_text(snapshots: list[dict], mesh: dict) -> str:
    """An XDMF 3 temporal collection of the background snapshots (the layout meshio's and
    ParaView's XDMF readers share: one mesh grid, included by every time step)."""
    ET.register_namespace("xi", XINCLUDE)
    root = ET.Element("Xdmf", Version="3.0")
    domain = ET.SubElement(root, "Domain")
    units = {name: f["units"] for s in snapshots for name, f in s["fields"].items()}
    for name, unit in units.items():
        ET.SubElement(domain, "Information", Name=f"units:{name}", Value=unit)
    grid = ET.SubElement(domain, "Grid", Name="mesh", GridType="Uniform")
    geometry = ET.SubElement(grid, "Geometry", GeometryType="XYZ")
    _data_item(geometry, f"{mesh['h5']}:/mesh/points", (mesh["points"], 3), "<f8")
    topology = ET.SubElement(grid, "Topology", TopologyType=XDMF_TOPOLOGY[mesh["cell_type"]],
                             NumberOfElements=str(mesh["cells"][0]))
    _data_item(topology, f"{mesh['h5']}:/mesh/cells", mesh["cells"], mesh["cell_dtype"])
    series = ET.SubElement(domain, "Grid", Name="background", GridType="Collection",
                           CollectionType="Temporal")
    pointer = 'xpointer(//Grid[@Name="mesh"]/*[self::Topology or self::Geometry])'
    for snap in snapshots:
        step = ET.SubElement(series, "Grid", Name=f"step_{snap['step']:07d}", GridType="Uniform")
        ET.SubElement(step, f"{{{XINCLUDE}}}include", xpointer=pointer)
        ET.SubElement(step, "Time", Value=repr(snap["t"]))
        for name, field in snap["fields"].items():
            shape = field["shape"]
            attr = ET.SubElement(step, "Attribute", Name=name, Center="Node",
                                 AttributeType="Vector" if len(shape) == 2 and shape[1] == 3
                                 else "Scalar")
            _data_item(attr, f"{snap['h5']}:/step_{snap['step']:07d}/{name}", shape,
                       field["dtype"])
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def pvd_text(entries: list[tuple[float, str]]) -> str:
    """A ParaView data collection: one ``DataSet`` per (time, VTU file)."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    collection = ET.SubElement(root, "Collection")
    for t, file in entries:
        ET.SubElement(collection, "DataSet", timestep=repr(t), group="", part="0", file=file)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def read_pvd(path) -> list[tuple[float, Path]]:
    """(time, VTU path) of each data set of a ``.pvd`` collection, in its order."""
    path = Path(path)
    root = ET.parse(path).getroot()
    return [(float(d.get("timestep")), path.parent / d.get("file"))
            for d in root.iter("DataSet")]
