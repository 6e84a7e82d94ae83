#pragma once
// Conversions between TriMesh and CGAL::Surface_mesh, for code that wants CGAL's algorithms.
// Include only from cgal_*.cpp translation units (CGAL headers are slow to compile).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

#include "geometry/mesh.h"

namespace wts {

using CgalKernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalPoint = CgalKernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<CgalPoint>;

SurfaceMesh ToSurfaceMesh(const TriMesh& mesh);
TriMesh FromSurfaceMesh(const SurfaceMesh& mesh);  // triangulates non-triangular faces

}  // namespace wts
