"""Steady heat conduction in FEniCSx (dolfinx 0.5) on a mesh file written by morphomesh.

    python3 docs/examples/dolfinx_conduction.py mesh.xdmf    # or mesh.msh

Reads the mesh with its cell tags (1 + phase: 1 matrix, 2 particles) and facet tags (100 top,
101 right, 102 bottom, 103 left, 200 the interface), solves -div(k grad T) = 0 with T = 1 on the
left side and T = 0 on the right, and prints the heat entering through the left side. The test
suite runs it with Debian's python3-dolfinx on the files write_mesh writes.
"""

import sys

import numpy as np
import ufl
from dolfinx import fem, io
from dolfinx.fem.petsc import LinearProblem
from mpi4py import MPI
from petsc4py import PETSc

TOP, RIGHT, BOTTOM, LEFT = 100, 101, 102, 103  # facet tags of the image sides
CONDUCTIVITY = {1: 1.0, 2: 10.0}  # cell tag -> k


def read(path):
    """The mesh, its cell tags and its facet tags, from a .xdmf or a .msh file."""
    if path.endswith(".xdmf"):  # the cells in NAME.xdmf, the facets in NAME_facets.xdmf
        with io.XDMFFile(MPI.COMM_WORLD, path, "r") as f:
            domain = f.read_mesh(name="mesh")
            cell_tags = f.read_meshtags(domain, name="mesh")
        domain.topology.create_connectivity(1, 2)
        with io.XDMFFile(MPI.COMM_WORLD, path[: -len(".xdmf")] + "_facets.xdmf", "r") as f:
            facet_tags = f.read_meshtags(domain, name="facet_tags")
        return domain, cell_tags, facet_tags
    import gmsh
    from dolfinx.io import gmshio

    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.open(path)
    domain, cell_tags, facet_tags = gmshio.model_to_mesh(gmsh.model, MPI.COMM_WORLD, 0, gdim=2)
    gmsh.finalize()
    return domain, cell_tags, facet_tags


def main(path):
    domain, cell_tags, facet_tags = read(path)
    V = fem.FunctionSpace(domain, ("Lagrange", 1))
    k = fem.Function(fem.FunctionSpace(domain, ("DG", 0)))  # one value per cell
    cell_dofs = k.function_space.dofmap.list.array[cell_tags.indices]
    k.x.array[cell_dofs] = [CONDUCTIVITY[t] for t in cell_tags.values]

    def side(tag):
        facets = facet_tags.indices[facet_tags.values == tag]
        return fem.locate_dofs_topological(V, 1, facets)

    bcs = [
        fem.dirichletbc(PETSc.ScalarType(1.0), side(LEFT), V),
        fem.dirichletbc(PETSc.ScalarType(0.0), side(RIGHT), V),
    ]
    T, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    a = k * ufl.inner(ufl.grad(T), ufl.grad(v)) * ufl.dx
    L = fem.Constant(domain, PETSc.ScalarType(0.0)) * v * ufl.dx
    options = {"ksp_type": "preonly", "pc_type": "lu"}
    Th = LinearProblem(a, L, bcs=bcs, petsc_options=options).solve()

    ds = ufl.Measure("ds", domain=domain, subdomain_data=facet_tags)
    n = ufl.FacetNormal(domain)
    flux = fem.assemble_scalar(fem.form(k * ufl.dot(ufl.grad(Th), n) * ds(LEFT)))
    flux = domain.comm.allreduce(flux, op=MPI.SUM)
    n_cells = domain.topology.index_map(2).size_global
    values, counts = np.unique(cell_tags.values, return_counts=True)
    tags = {int(v): int(c) for v, c in zip(values, counts, strict=True)}
    sides = sorted(set(facet_tags.values.tolist()))
    print(f"{n_cells} triangles, cells per tag {tags}, facet tags {sides}")
    print(f"heat entering through the left side: {flux:.12g}")
    return flux


if __name__ == "__main__":
    main(sys.argv[1])
