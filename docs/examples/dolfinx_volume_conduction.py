"""Steady heat conduction in FEniCSx (dolfinx 0.5) on a volume mesh written by morphomesh.

    python3 docs/examples/dolfinx_volume_conduction.py cell.xdmf 1=1.0,2=10.0

Reads the tetrahedra with their cell tags (k + 1 for the k-th label by value) from
``cell.xdmf`` and the face sets from ``cell_facets.xdmf`` (104 left, 105 right: the first and
last column; 100-103 the other box sides, 200 + k the interfaces), solves -div(k grad T) = 0
with T = 1 on the left side and T = 0 on the right, and prints the heat entering through the
left side. The second argument gives k per cell tag. The test suite runs it with Debian's
python3-dolfinx on the files write_mesh writes.
"""

import sys

import ufl
from dolfinx import fem, io
from dolfinx.fem.petsc import LinearProblem
from mpi4py import MPI
from petsc4py import PETSc

LEFT, RIGHT = 104, 105  # facet tags of the first and last column's box sides


def main(path, conductivity):
    with io.XDMFFile(MPI.COMM_WORLD, path, "r") as f:
        domain = f.read_mesh(name="mesh")
        cell_tags = f.read_meshtags(domain, name="mesh")
    domain.topology.create_connectivity(2, 3)
    with io.XDMFFile(MPI.COMM_WORLD, path[: -len(".xdmf")] + "_facets.xdmf", "r") as f:
        facet_tags = f.read_meshtags(domain, name="facet_tags")
    V = fem.FunctionSpace(domain, ("Lagrange", 1))
    k = fem.Function(fem.FunctionSpace(domain, ("DG", 0)))
    dofs = k.function_space.dofmap.list.array[cell_tags.indices]
    k.x.array[dofs] = [conductivity[int(t)] for t in cell_tags.values]

    def side(tag):
        return fem.locate_dofs_topological(V, 2, facet_tags.indices[facet_tags.values == tag])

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
    n_cells = domain.topology.index_map(3).size_global
    print(f"{n_cells} tetrahedra, facet tags {sorted(set(facet_tags.values.tolist()))}")
    print(f"heat entering through the left side: {flux:.12g}")
    return flux


if __name__ == "__main__":
    ks = dict(item.split("=") for item in sys.argv[2].split(","))
    main(sys.argv[1], {int(t): float(v) for t, v in ks.items()})
