"""The periodic vertex pairs of a morphomesh file in FEniCSx (dolfinx 0.5), as dolfinx nodes.

    python3 docs/examples/dolfinx_periodic_pairs.py mesh.xdmf    # or mesh.msh (Gmsh 4.1)

dolfinx renumbers the nodes it reads: ``domain.geometry.input_global_indices[i]`` is the index
in the file of its geometry node i. The pairs (file indices: the node attributes
``periodic_x``/``periodic_y`` of an .xdmf, each node's partner or -1, the ``$Periodic`` links
of a Gmsh 4.1 file) become pairs of
geometry nodes, the left (bottom) node first; a periodic constraint (dolfinx_mpc's
``create_periodic_constraint``, or your own elimination) ties the degrees of freedom at them.
Prints how many pairs there are and how far each right (top) node is from its partner moved by
the cell's width (height). Serial.
"""

import sys

import numpy as np
from mpi4py import MPI


def read(path):
    """The mesh and its periodic pairs in the file's vertex numbering (0-based)."""
    if path.endswith(".xdmf"):
        import xml.etree.ElementTree as ET

        from dolfinx import io

        with io.XDMFFile(MPI.COMM_WORLD, path, "r") as f:
            domain = f.read_mesh(name="mesh")
        pairs = []
        for name in ("periodic_x", "periodic_y"):  # each node's partner, -1 for none
            item = ET.parse(path).getroot().find(f"Domain/Grid/Attribute[@Name='{name}']/DataItem")
            partner = np.array(item.text.split(), dtype=np.int64)
            pairs.append(np.c_[np.flatnonzero(partner >= 0), partner[partner >= 0]])
        return domain, np.concatenate(pairs)
    import gmsh
    from dolfinx.io import gmshio

    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.open(path)
    links = []
    for side in (101, 100):  # right (a copy of left, 103), top (of bottom, 102)
        _, nodes, masters, _ = gmsh.model.mesh.getPeriodicNodes(1, side)
        links.append(np.c_[masters, nodes].astype(np.int64) - 1)  # node tag - 1: file index
    domain, _, _ = gmshio.model_to_mesh(gmsh.model, MPI.COMM_WORLD, 0, gdim=2)
    gmsh.finalize()
    return domain, np.concatenate(links)


def main(path):
    domain, file_pairs = read(path)
    inputs = np.asarray(domain.geometry.input_global_indices)
    node_of = np.full(inputs.max() + 1, -1)
    node_of[inputs] = np.arange(len(inputs))  # file index -> dolfinx geometry node
    pairs = node_of[file_pairs]
    x = domain.geometry.x[:, :2]
    width, height = x.max(axis=0) - x.min(axis=0)
    d = x[pairs[:, 1]] - x[pairs[:, 0]]
    shift = np.where(np.isclose(d[:, 0], width)[:, None], [width, 0.0], [0.0, height])
    print(f"{len(pairs)} periodic pairs of dolfinx nodes")
    print(f"largest distance from the partner moved by the cell: {np.abs(d - shift).max():.3g}")
    return pairs


if __name__ == "__main__":
    main(sys.argv[1])
